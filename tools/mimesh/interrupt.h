// SIGINT and SIGTERM for the mimesh subcommands that write meshes: the only signal handlers in
// the project (the libraries take a CancelToken, cancel.h). The first signal requests the
// token: every stage stops within a batch of work, the run unwinds through its error path
// (removing its temporary and spill files) and main() exits with 128 + the signal, 130 for
// SIGINT and 143 for SIGTERM, as shells and batch loops expect. A second signal ends the
// process at once with the same code; the next run removes what it leaves
// (stale_temporaries.h). Blocking system calls are not restarted after the signal.
#pragma once

#include "mi/cancel.h"

namespace mi::cli {

/// Installs the handlers (idempotent). Subcommands that never check the token (check,
/// compare) leave the default action, which ends them at once with the same exit status.
void installInterruptHandlers();

/// The token the handlers request.
const CancelToken& interruptToken();

/// The first signal received, or 0.
int interruptSignal();

}  // namespace mi::cli

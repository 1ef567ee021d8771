#include "interrupt.h"

#include <unistd.h>

#include <atomic>
#include <csignal>

namespace mi::cli {

namespace {

CancelToken g_token;
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "read and written by a signal handler");

void onSignal(int signo) {
  int none = 0;
  if (!g_signal.compare_exchange_strong(none, signo)) ::_exit(128 + g_signal.load());
  g_token.request();
}

}  // namespace

void installInterruptHandlers() {
  static const bool installed = [] {
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: a blocked read or open returns EINTR and the run unwinds
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
    return true;
  }();
  (void)installed;
}

const CancelToken& interruptToken() { return g_token; }

int interruptSignal() { return g_signal.load(); }

}  // namespace mi::cli

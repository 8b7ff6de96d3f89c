#include "core/signals.h"

#include <atomic>
#include <csignal>

namespace chdqn {
namespace {
std::atomic<int> g_signal{0};  // NOLINT: signal handlers can only reach static state
extern "C" void on_signal(int sig) { g_signal.store(sig); }
}  // namespace

void StopRequest::install() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequest::requested() { return g_signal.load() != 0; }
int StopRequest::signal_number() { return g_signal.load(); }

}  // namespace chdqn

#include "core/signals.h"

#include <atomic>
#include <csignal>

namespace chdqn {
namespace {
std::atomic<int> g_signal{0};    // NOLINT: signal handlers can only reach static state
struct sigaction g_previous[3];  // NOLINT: the actions install() replaced (kSignals)
bool g_installed = false;        // NOLINT
extern "C" void on_signal(int sig) { g_signal.store(sig); }
// SIGHUP too: a closed terminal or ssh session stops a run the same way (checkpoint, exit 3).
constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};

void set_mask(int how) {
  sigset_t set;
  sigemptyset(&set);
  for (const int sig : kSignals) sigaddset(&set, sig);
  sigprocmask(how, &set, nullptr);
}
}  // namespace

void StopRequest::install() {
  if (!g_installed) {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;  // a signal does not fail a read or write in progress
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &g_previous[i]);
    g_installed = true;
  }
  set_mask(SIG_UNBLOCK);
}

void StopRequest::uninstall() {
  if (g_installed) {
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &g_previous[i], nullptr);
    g_installed = false;
  }
  set_mask(SIG_UNBLOCK);
  if (const int sig = g_signal.load(); sig != 0) std::raise(sig);
}

bool StopRequest::requested() { return g_signal.load() != 0; }
int StopRequest::signal_number() { return g_signal.load(); }

}  // namespace chdqn

// Linked into every program and test that runs Cyclone DDS (empty unless built with TSan, the
// `tsan` preset). Debian's libddsc is not instrumented, so the synchronisation of its own threads
// (gc, tev, recv) is invisible to TSan and reports land entirely inside libddsc. They are
// suppressed for that library only; our code (wrappers, sinks, mailboxes, the callers' threads)
// stays checked (docs/ipc.md "Tests and sanitizers").
#if defined(__SANITIZE_THREAD__)
extern "C" const char* __tsan_default_suppressions() {
  return "called_from_lib:libddsc.so.0debian\nrace:libddsc.so.0debian\nmutex:libddsc.so.0debian\n";
}
#endif

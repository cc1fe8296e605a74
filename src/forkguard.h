/*
** forkguard.h -- fork() only while the process is single-threaded.
**
** A child made by fork() has one thread: the caller's. A lock that another
** thread of the parent held at that moment (malloc's arena, the ASan
** allocator, fontconfig's, stdio's) stays locked in the child forever, and
** the child's first malloc hangs. The report's figure workers, its animation
** process and the bond-graph `dot` are forked, so every fork goes through
** sl_fork, which aborts with a message naming the caller when
** /proc/self/status shows more than one thread: a hang that appears once in
** a hundred runs becomes an abort in every run, in the tests.
*/
#ifndef SL_FORKGUARD_H
#define SL_FORKGUARD_H

#include <sys/types.h>

/* The number of threads of this process (Threads: of /proc/self/status);
** -1 when it cannot be read (no /proc). */
int sl_thread_count(void);

/* fork(), after checking that this process has one thread (a thread that
** ends within 5 s is waited for: libraries start short-lived ones, such as
** Pango's fontconfig loader); with more it writes "shiftlab: internal error: WHO: fork() with N threads running ..."
** to stderr and aborts. No /proc: forks unchecked. stdio is flushed first. */
pid_t sl_fork(const char *who);

#endif

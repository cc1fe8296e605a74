/*
** forkguard.c -- fork() only while single-threaded (see forkguard.h).
*/
#include "forkguard.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

int sl_thread_count(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    if (!f) return -1;
    char line[256];
    int n = -1;
    while (fgets(line, sizeof line, f))
        if (strncmp(line, "Threads:", 8) == 0) {
            n = atoi(line + 8);
            break;
        }
    fclose(f);
    return n;
}

pid_t sl_fork(const char *who)
{
    /* a thread that is ending (a library's detached start-up thread, such as
    ** Pango's fontconfig loader; one just joined, still counted) is waited
    ** for, up to 5 s (a loaded CI machine can hold it past 0.5 s; a thread of
    ** our own that runs on is still caught, 5 s later): it releases its locks
    ** as it ends */
    int n = sl_thread_count();
    for (int i = 0; n > 1 && i < 1000; i++) {
        struct timespec ts = {0, 5 * 1000 * 1000};
        nanosleep(&ts, NULL);
        n = sl_thread_count();
    }
    if (n > 1) {
        /* no stdio: another thread may hold its lock */
        char msg[400];
        int len = snprintf(msg, sizeof msg,
                           "shiftlab: internal error: %s: fork() with %d threads running (the "
                           "child could wait forever for a lock another thread holds); fork "
                           "before starting threads\n", who ? who : "?", n);
        if (len > 0) {
            ssize_t w = write(2, msg, (size_t)len < sizeof msg ? (size_t)len : sizeof msg - 1);
            (void)w;
        }
        abort();
    }
    fflush(NULL);
    return fork();
}

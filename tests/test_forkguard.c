/*
** test_forkguard.c -- sl_fork (src/forkguard.c): the thread count read from
** /proc/self/status; a fork in a single-threaded process works; a fork while
** another thread runs for longer than 5 s aborts (one that ends sooner is
** waited for), with a message naming the caller, instead of
** making a child that may hang on a lock that thread held.
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "forkguard.h"

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t cv = PTHREAD_COND_INITIALIZER;
static int stop;

static void *idle(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&mu);
    while (!stop) pthread_cond_wait(&cv, &mu);
    pthread_mutex_unlock(&mu);
    return NULL;
}

static void stop_idle(pthread_t t)
{
    pthread_mutex_lock(&mu);
    stop = 1;
    pthread_cond_broadcast(&cv);
    pthread_mutex_unlock(&mu);
    pthread_join(t, NULL);
    stop = 0;
}

static void test_thread_count(void **st)
{
    (void)st;
    int n0 = sl_thread_count();
    assert_true(n0 >= 1);
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, idle, NULL), 0);
    assert_int_equal(sl_thread_count(), n0 + 1);
    stop_idle(t);
    assert_int_equal(sl_thread_count(), n0);
}

static void test_fork_single(void **st)
{
    (void)st;
    assert_int_equal(sl_thread_count(), 1);
    pid_t p = sl_fork("test");
    if (p == 0) _exit(7);
    assert_true(p > 0);
    int s = 0;
    assert_int_equal(waitpid(p, &s, 0), p);
    assert_true(WIFEXITED(s));
    assert_int_equal(WEXITSTATUS(s), 7);
}

static void *brief(void *arg)
{
    (void)arg;
    struct timespec ts = {0, 50 * 1000 * 1000};
    nanosleep(&ts, NULL);
    return NULL;
}

/* A detached thread that ends 50 ms later (as Pango's fontconfig loader
** does) is waited for: the fork happens once it is gone. */
static void test_fork_waits_for_ending_thread(void **st)
{
    (void)st;
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, brief, NULL), 0);
    pthread_detach(t);
    pid_t p = sl_fork("test");
    if (p == 0) _exit(sl_thread_count() == 1 ? 5 : 6);
    assert_true(p > 0);
    int s = 0;
    assert_int_equal(waitpid(p, &s, 0), p);
    assert_true(WIFEXITED(s));
    assert_int_equal(WEXITSTATUS(s), 5);
    assert_int_equal(sl_thread_count(), 1);
}

/* In a child of our own (forked while single-threaded): start a thread,
** then sl_fork. It must abort (SIGABRT) before forking, saying why. */
static void test_fork_threads_aborts(void **st)
{
    (void)st;
    int pfd[2];
    assert_int_equal(pipe(pfd), 0);
    pid_t p = fork();
    if (p == 0) {
        close(pfd[0]);
        dup2(pfd[1], 2);
        signal(SIGABRT, SIG_DFL);
        pthread_t t;
        if (pthread_create(&t, NULL, idle, NULL) != 0) _exit(90);
        pid_t q = sl_fork("the test's worker");
        if (q == 0) _exit(91); /* the grandchild: must never exist */
        _exit(92);
    }
    assert_true(p > 0);
    close(pfd[1]);
    char buf[1024];
    size_t n = 0;
    ssize_t r;
    while (n + 1 < sizeof buf && (r = read(pfd[0], buf + n, sizeof buf - 1 - n)) > 0) n += (size_t)r;
    buf[n] = 0;
    close(pfd[0]);
    int s = 0;
    assert_int_equal(waitpid(p, &s, 0), p);
    if (!WIFSIGNALED(s)) fail_msg("no abort: status %d, stderr: %s", s, buf);
    assert_int_equal(WTERMSIG(s), SIGABRT);
    if (!strstr(buf, "the test's worker: fork() with 2 threads running"))
        fail_msg("message: %s", buf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_thread_count),
        cmocka_unit_test(test_fork_single),
        cmocka_unit_test(test_fork_waits_for_ending_thread),
        cmocka_unit_test(test_fork_threads_aborts),
    };
    return cmocka_run_group_tests_name("forkguard", tests, NULL, NULL);
}

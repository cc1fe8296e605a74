/*
** targets.h -- fuzz targets: each takes arbitrary bytes and must return 0
** without crashing, leaking or hanging. Built as libFuzzer binaries by
** `make fuzz` and replayed over tests/fuzz/corpus/ by `make test`.
*/
#ifndef SL_FUZZ_TARGETS_H
#define SL_FUZZ_TARGETS_H
#include <stddef.h>
#include <stdint.h>

int fuzz_scenario(const uint8_t *d, size_t n);
int fuzz_csv(const uint8_t *d, size_t n);
int fuzz_tmpl(const uint8_t *d, size_t n);
int fuzz_netlist(const uint8_t *d, size_t n);

#endif

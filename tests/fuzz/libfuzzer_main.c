/* libFuzzer entry: FUZZ_TARGET names one of the functions in targets.h. */
#include "targets.h"
int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n);
int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n)
{
    return FUZZ_TARGET(d, n);
}

#include "dsp/cpu.h"

#include "meshwave/meshwave.h"

uint32_t mw_cpu_flags(void)
{
    uint32_t flags = 0;
#if defined(__GNUC__) && defined(__x86_64__)
    /* __builtin_cpu_supports also checks that the OS saves the registers. */
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2"))
        flags |= MW_CPU_AVX2;
    if (__builtin_cpu_supports("avx512f"))
        flags |= MW_CPU_AVX512;
#endif
    return flags;
}

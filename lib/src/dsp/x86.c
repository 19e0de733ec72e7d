#include "dsp/x86.h"

#include "meshwave/meshwave.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include "dsp/kernels_tmpl.h"

/* Neither target enables FMA, and -ffp-contract=off would keep it out
 * anyway: the twins round as the C versions do. */
MW_DEFINE_KERNELS(avx2, __attribute__((target("avx2"))));
MW_DEFINE_KERNELS(avx512, __attribute__((target("avx512f"))));

void mw_dsp_init_x86(mw_dsp *dsp, uint32_t flags)
{
    if (flags & MW_CPU_AVX2)
        *dsp = kernels_avx2;
    if (flags & MW_CPU_AVX512)
        *dsp = kernels_avx512;
}
#else
void mw_dsp_init_x86(mw_dsp *dsp, uint32_t flags)
{
    (void)dsp;
    (void)flags;
}
#endif

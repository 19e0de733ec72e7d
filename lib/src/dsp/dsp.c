#include "dsp/dsp.h"

#include "dsp/kernels_tmpl.h"
#include "dsp/x86.h"

/* The C versions use what the target's baseline has (SSE2 on x86-64). */
MW_DEFINE_KERNELS(c, );

void mw_dsp_init(mw_dsp *dsp, uint32_t flags)
{
    *dsp = kernels_c;
    mw_dsp_init_x86(dsp, flags);
}

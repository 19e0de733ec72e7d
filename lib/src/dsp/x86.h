/*
 * The x86-64 twins of the hot loops (dsp.h). Elsewhere this compiles to
 * nothing and the C versions stay.
 */
#ifndef MW_DSP_X86_H
#define MW_DSP_X86_H

#include <stdint.h>

#include "dsp/dsp.h"

/* Swaps into dsp the twins that the MW_CPU_* flags allow, the widest last. */
void mw_dsp_init_x86(mw_dsp *dsp, uint32_t flags);

#endif

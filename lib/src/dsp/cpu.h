/*
 * What the CPU offers the hot loops (dsp.h).
 */
#ifndef MW_CPU_H
#define MW_CPU_H

#include <stdint.h>

/* The MW_CPU_* features (meshwave.h) this machine has and its OS enables. */
uint32_t mw_cpu_flags(void);

#endif

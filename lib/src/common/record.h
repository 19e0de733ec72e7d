#ifndef MW_RECORD_H
#define MW_RECORD_H
/* The record framing and its CRC (mw_record_write, mw_record_parse,
 * mw_crc32) are public API: meshwave/meshwave.h declares them. */
#include "meshwave/meshwave.h"
#endif

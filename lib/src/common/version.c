/* Version queries and error strings. */
#include "meshwave/meshwave.h"

unsigned mw_version_number(void) { return MW_VERSION_NUMBER; }

#define MW_STR2(x) #x
#define MW_STR(x) MW_STR2(x)

const char *mw_version_string(void)
{
    return MW_STR(MW_VERSION_MAJOR) "." MW_STR(MW_VERSION_MINOR) "." MW_STR(MW_VERSION_PATCH);
}

const char *mw_strerror(int err)
{
    switch (err) {
    case MW_OK: return "success";
    case MW_EAGAIN: return "more input is needed";
    case MW_EINVAL: return "invalid argument";
    case MW_ENOMEM: return "out of memory";
    case MW_ECORRUPT: return "the stream is corrupt";
    case MW_EVERSION: return "unsupported stream format version";
    case MW_ELIMIT: return "the stream exceeds a configured limit";
    case MW_ESTATE: return "operation not valid in this state";
    case MW_EIO: return "input/output error";
    case MW_EFORMAT: return "malformed mesh or point-cache file";
    case MW_EEOF: return "end of stream";
    case MW_ERANGE: return "positions outside what the encoder can code";
    default: return err > 0 ? "success" : "unknown error";
    }
}

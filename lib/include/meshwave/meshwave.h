/*
 * meshwave: a streaming wavelet codec for animated meshes of fixed topology.
 *
 * One animation is V vertices moving over F frames, with a triangle list that
 * never changes. The encoder turns frames into packets; the decoder turns
 * packets back into frames, and can hand out frames before the whole stream has
 * arrived. Every function here is safe to call with data from an untrusted
 * stream unless its comment says otherwise. The library never prints.
 */
#ifndef MESHWAVE_MESHWAVE_H
#define MESHWAVE_MESHWAVE_H

#include <stddef.h>
#include <stdint.h>

#include "meshwave/export.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MW_VERSION_MAJOR 0
#define MW_VERSION_MINOR 2
#define MW_VERSION_PATCH 0
#define MW_VERSION_NUMBER (MW_VERSION_MAJOR * 10000 + MW_VERSION_MINOR * 100 + MW_VERSION_PATCH)

/* Version of the .mwv bitstream this library writes. It reads this one and
 * every earlier one back to MW_FORMAT_VERSION_OLDEST. */
#define MW_FORMAT_VERSION 4
#define MW_FORMAT_VERSION_OLDEST 1

/* The library version as MW_VERSION_NUMBER computes it, and as "0.2.0". */
MW_API unsigned mw_version_number(void);
MW_API const char *mw_version_string(void);

/* Every function that can fail returns 0 or a positive count on success and
 * one of these negative codes on failure. */
typedef enum mw_error {
    MW_OK = 0,
    MW_EAGAIN = -1,   /* no output yet: send more input */
    MW_EINVAL = -2,   /* an argument is out of range or inconsistent */
    MW_ENOMEM = -3,   /* an allocation failed */
    MW_ECORRUPT = -4, /* the stream is malformed */
    MW_EVERSION = -5, /* the stream's format version is not supported */
    MW_ELIMIT = -6,   /* the stream exceeds a limit set by the caller */
    MW_ESTATE = -7,   /* the call is not valid in the object's current state */
    MW_EIO = -8,      /* reading or writing a file failed (see errno) */
    MW_EFORMAT = -9,  /* a mesh or point-cache file is malformed */
    MW_EEOF = -10,    /* no more output: the stream has ended */
    MW_ERANGE = -11   /* positions the encoder cannot code (MW_POSITION_MAX, MW_EXTENT_MIN) */
} mw_error;

/* A static, human-readable sentence for an error code; never NULL. */
MW_API const char *mw_strerror(int err);

typedef enum mw_profile {
    MW_PROFILE_DEFAULT = 0, /* the best codec we have: range coding, prediction */
    MW_PROFILE_PAPER = 1    /* the published chain: threshold, uniform quantiser, Huffman */
} mw_profile;

typedef enum mw_prefilter {
    MW_PREFILTER_POSITION = 0,     /* p(k) itself */
    MW_PREFILTER_VELOCITY = 1,     /* p(k) - p(k-1) */
    MW_PREFILTER_ACCELERATION = 2  /* p(k) - 2 p(k-1) + p(k-2) */
} mw_prefilter;

typedef enum mw_order {
    MW_ORDER_TIME = 0,        /* nodes sorted by first frame: frames complete in order */
    MW_ORDER_DEPTH_FIRST = 1, /* the paper's order: depth first over the tree */
    MW_ORDER_PROGRESSIVE = 2  /* coarse to fine over the whole segment */
} mw_order;

typedef struct mw_encoder_settings {
    mw_profile profile;
    mw_prefilter prefilter;   /* default profile: POSITION; paper: VELOCITY */
    mw_order order;           /* TIME */
    uint32_t segment_frames;  /* frames per independent tree; 0 = one tree for all. With
                                 levels 0 in the default profile (--rmse), the encoder may
                                 also cut a tree where its motion comes to rest (doc/codec.md):
                                 this is then the most frames a tree has */
    uint64_t total_frames;    /* frames that will be sent, written in the header; 0 = unknown.
                                 More are refused; fewer are fine (END has the count) */
    uint32_t fps_num, fps_den;/* frame rate, 25/1 unless set */
    double rmse;              /* target RMS error / bbox diagonal (default profile), 1e-4 */
    double bpfv;              /* target bits per vertex per frame instead of rmse; 0 = off */
    double tolerance;         /* paper: drop |c| < tolerance; < 0 = not set */
    double keep;              /* paper: keep this fraction of coefficients; 0 = not set */
    double step;              /* paper: quantiser step; 0 = derived from the threshold */
    uint32_t packet_bytes;    /* aim for packets of about this size; 0 = about 16 a segment,
                                 between 1400 bytes and 64 KiB */
    uint32_t effort;          /* default profile, --rmse mode: 0 rounds each coefficient to
                                 nearest (the default, fastest); 1 rounds it toward the
                                 coder's prediction where that saves more bits than it costs
                                 error (about 5% smaller at the same error, about half the
                                 encoding speed) */
    uint32_t levels;          /* wavelet levels of a segment's transform, 1..MW_MAX_LEVELS;
                                 0 (default) = the profile's: the default profile measures
                                 each segment and picks 1..MW_LEVELS_DEFAULT (with a bpfv
                                 target: MW_LEVELS_DEFAULT), paper MW_MAX_LEVELS. Fewer levels keep every node's
                                 support short (about 2^(levels+2) frames), so frames
                                 complete soon after their bytes arrive; more reach
                                 further in time (see doc/codec.md) */
    uint32_t uniform_steps;   /* default profile, --rmse mode: 0 (default) lets the quantiser
                                 step vary along time, coarser where the motion is busy and
                                 finer where it is calm, at the same overall error and
                                 fewer bytes (doc/codec.md); 1 keeps one step a segment */
    uint32_t threads;         /* threads coding segments, 0 ... MW_THREADS_MAX: 0 = one per
                                 online core, 1 (the default) = the calling thread alone.
                                 The stream is the same at every count; with more than one,
                                 a segment's packets come out once it is coded, later */
    uint32_t reserved[4];     /* zero; room for new settings without an ABI break */
} mw_encoder_settings;

/* The most threads an encoder or decoder takes (its settings' threads). */
#define MW_THREADS_MAX 64

/* The highest mw_encoder_settings.effort. */
#define MW_EFFORT_MAX 1

/* mw_encoder_settings.levels: MW_MAX_LEVELS analyses a segment all the way
 * down to its four coarsest scaling functions (the published design). */
#define MW_MAX_LEVELS 16
#define MW_LEVELS_DEFAULT 3

/*
 * The bounds of mw_encoder_settings, in one place: mw_encoder_settings_check
 * applies exactly these, and the tool and the plugin take their option
 * ranges from them. "Below" bounds are exclusive.
 *   rmse            0 <= rmse < MW_RMSE_MAX; 0 only with a bpfv target or the
 *                   paper profile
 *   bpfv            0 <= bpfv < MW_BPFV_MAX (0 = off)
 *   tolerance       finite (negative = not set)
 *   keep            0 <= keep <= MW_KEEP_MAX (0 = not set)
 *   step            0 <= step, finite (0 = derived)
 *   segment_frames  0 ... MW_SEGMENT_FRAMES_MAX (0 = one tree)
 *   total_frames    0 ... MW_TOTAL_FRAMES_MAX (0 = unknown)
 *   fps_num/fps_den both at least 1
 *   effort          0 ... MW_EFFORT_MAX; levels 0 ... MW_MAX_LEVELS
 *   uniform_steps   0 or 1; profile, prefilter, order: one of their enums
 *   threads         0 ... MW_THREADS_MAX
 * packet_bytes and reserved take any value.
 */
#define MW_RMSE_MAX 1.0
#define MW_BPFV_MAX 1e6
#define MW_KEEP_MAX 1.0
/* The longest tree the format allows: 2^MW_MAX_LEVELS + 3 frames. */
#define MW_SEGMENT_FRAMES_MAX ((1u << MW_MAX_LEVELS) + 3)
#define MW_TOTAL_FRAMES_MAX ((uint64_t)1 << 40)

/* Fills *s with the defaults of the default profile. */
MW_API void mw_encoder_default_settings(mw_encoder_settings *s);

/* Fills *s with the paper profile's defaults: velocity, keep 10%, Huffman. */
MW_API void mw_encoder_paper_settings(mw_encoder_settings *s);

/* Checks every field of *s against the bounds above. Returns MW_OK with
 * *bad_field NULL, or MW_EINVAL with *bad_field the name of the first field
 * out of range as spelled in mw_encoder_settings ("rmse", "segment_frames";
 * "settings" when s is NULL). bad_field may be NULL. mw_encoder_open refuses
 * exactly the settings this refuses. */
MW_API int mw_encoder_settings_check(const mw_encoder_settings *s, const char **bad_field);

typedef enum mw_packet_type {
    MW_PACKET_HEADER = 0, /* format, topology, first positions, parameters */
    MW_PACKET_KEY = 1,    /* the positions a segment starts from (segments after the first) */
    MW_PACKET_NODES = 2,  /* wavelet coefficients of a run of nodes */
    MW_PACKET_END = 3     /* end of stream, with the final frame count */
} mw_packet_type;

/* One packet as the encoder hands it out. data stays valid until the next
 * call on the encoder. Frame numbers count from the start of the stream. */
typedef struct mw_packet {
    const uint8_t *data;
    size_t size;
    mw_packet_type type;
    uint32_t segment;         /* segment index */
    uint64_t first_frame;     /* first frame whose reconstruction uses this packet */
    uint64_t last_frame;      /* last such frame */
    uint64_t frames_complete; /* frames a decoder can complete once it holds
                                 every packet up to and including this one */
    int sync;                 /* 1: decoding can start here (header, segment start) */
} mw_packet;

/*
 * The .mwv file frames each packet as a record:
 *   'M' 'W' | payload length (u32 little-endian) | payload | CRC-32 of payload (u32 LE)
 * so that a parser can split a file without decoding it.
 */
#define MW_RECORD_OVERHEAD 10
/* Largest payload a record may hold; a longer length is corruption. */
#define MW_RECORD_MAX_PAYLOAD (1u << 28)

/* CRC-32 of n bytes at p, the ISO-HDLC one that zlib and PNG compute (a
 * record's check value). Any input is safe; p may be NULL when n is 0. RTP
 * names a stream header by the low 24 bits of its CRC (doc/rtp.md). */
MW_API uint32_t mw_crc32(const uint8_t *p, size_t n);

/* Writes the record for a payload into out (size + MW_RECORD_OVERHEAD bytes). */
MW_API void mw_record_write(uint8_t *out, const uint8_t *payload, size_t size);

/*
 * Looks for one record at the start of buf. Returns MW_OK with *payload,
 * *size and *consumed set, MW_EAGAIN when buf holds only part of a record
 * (*consumed is then the total record size when known, else 0), or
 * MW_ECORRUPT when the bytes are not a record or the CRC does not match.
 */
MW_API int mw_record_parse(const uint8_t *buf, size_t len, const uint8_t **payload,
                           size_t *size, size_t *consumed);

/* What a packet says about itself, read without decoding its coefficients. */
typedef struct mw_packet_info {
    mw_packet_type type;
    uint32_t segment;
    uint64_t first_frame, last_frame; /* frames whose reconstruction uses it */
    uint64_t segment_start;           /* first frame of its segment */
    uint32_t segment_frames;          /* frames in its segment */
    int sync;                         /* decoding can start here */
} mw_packet_info;

/* Reads a packet's own description; MW_ECORRUPT when it is not a packet.
 * For a header, segment fields are 0 and last_frame is total_frames - 1 (or 0). */
MW_API int mw_packet_probe(const uint8_t *data, size_t size, mw_packet_info *info);

typedef struct mw_encoder mw_encoder;

/*
 * Creates an encoder for meshes of num_vertices vertices and num_triangles
 * triangles (3 indices each, copied; may be NULL when num_triangles is 0).
 * Returns MW_OK, MW_EINVAL for bad settings or an index >= num_vertices,
 * MW_ENOMEM. *out is NULL on failure.
 */
MW_API int mw_encoder_open(mw_encoder **out, const mw_encoder_settings *s,
                           uint32_t num_vertices, const uint32_t *triangles,
                           uint32_t num_triangles);

/* What the encoder codes: every coordinate within +-MW_POSITION_MAX (far
 * beyond any scene, and far enough inside float's range that no step of
 * the transform overflows), and an animation whose bounding box, once it
 * has any extent, is at least MW_EXTENT_MIN across (errors are relative
 * to it; below it the error asked for cannot be met). */
#define MW_POSITION_MAX 1e30
#define MW_EXTENT_MIN 1e-12

/* Queues one frame of 3 * num_vertices floats (x, y, z per vertex), copied.
 * Returns MW_OK, MW_EINVAL for NaN or Inf, MW_ERANGE for a coordinate
 * beyond MW_POSITION_MAX or, when a segment is coded, a box under
 * MW_EXTENT_MIN, MW_ESTATE after finish, MW_ENOMEM. */
MW_API int mw_encoder_send_frame(mw_encoder *enc, const float *xyz);

/* Declares the end of input; the last segment is coded and an END packet
 * with the real frame count follows. Fewer frames than total_frames is
 * allowed (decoders believe END); MW_EINVAL when no frame was sent. */
MW_API int mw_encoder_finish(mw_encoder *enc);

/* Takes the next packet. MW_OK with *pkt filled, MW_EAGAIN when the encoder
 * needs more frames (or finish), MW_EEOF after the END packet. */
MW_API int mw_encoder_get_packet(mw_encoder *enc, mw_packet *pkt);

/* Frees the encoder; takes NULL; sets *enc to NULL. */
MW_API void mw_encoder_close(mw_encoder **enc);

typedef struct mw_decoder_settings {
    uint32_t max_vertices;   /* reject streams with more vertices; default 1 << 22 */
    uint32_t max_triangles;  /* default 1 << 23 */
    uint64_t max_memory;     /* bytes of coefficients held at once; default 1 GiB. Besides
                                these the decoder holds a few frames, 8 reference nodes
                                (3 * V int32 each) and chained packets waiting for their
                                reference, at most a quarter of this and 64 MiB */
    uint32_t cpu_flags_off;  /* MW_CPU_* features not to use even where the CPU has them;
                                default 0: all it has. Every choice decodes to the same
                                bits; MW_CPU_ALL gives the portable C loops alone */
    uint32_t threads;        /* threads decoding packets, 0 ... MW_THREADS_MAX: 0 = one per
                                online core, 1 (the default) = the calling thread alone.
                                Frames are the same at every count. With more than one,
                                NODES packets are decoded in the background while more are
                                sent (send several before asking for frames), and an error
                                in one comes back later (mw_decoder_flush). Their decoded
                                values, kept from packet to packet, add at most another
                                quarter of max_memory, and each thread a copy of the
                                mesh's prediction tables */
    uint32_t reserved[6];
} mw_decoder_settings;

/* CPU features the decoder's vectorised loops need (x86-64; elsewhere there
 * are none and the portable loops run). A twin runs when the CPU has its
 * feature and cpu_flags_off does not name it. */
#define MW_CPU_AVX2   (1u << 0)
#define MW_CPU_AVX512 (1u << 1) /* AVX-512 F */
#define MW_CPU_ALL    0xFFFFFFFFu

MW_API void mw_decoder_default_settings(mw_decoder_settings *s);

/* What a header says. triangles points into the decoder and lives as long as it. */
typedef struct mw_stream_info {
    int format_version;
    mw_profile profile;
    mw_prefilter prefilter;
    mw_order order;
    uint32_t num_vertices;
    uint32_t num_triangles;
    const uint32_t *triangles;
    uint64_t total_frames;    /* 0 = unknown (live) */
    uint32_t segment_frames;  /* frames per segment, 0 = one segment; from format version 3
                                 the most a segment has (0 = no bound): the encoder may cut
                                 shorter ones, and each packet names its segment's start */
    uint32_t fps_num, fps_den;
    uint32_t levels;          /* wavelet levels per segment (version 1: MW_MAX_LEVELS); from
                                 version 3 the most a segment has */
    /* What the decoder has predicted since it was opened, for data that was
     * lost or late when its frames were due (best effort only): */
    uint32_t concealed_keys;  /* KEYs: the segment started from the frames before it */
    uint32_t concealed_nodes; /* scaling nodes, from those beside them */
    uint32_t concealed_frames;/* frames of a segment not held at all, from the last motion */
    uint32_t reserved[4];     /* zero; room for more without an ABI break (0.2.0 added
                                 levels and this; 0.1.0 callers must be rebuilt) */
} mw_stream_info;

typedef struct mw_decoder mw_decoder;

/* Creates a decoder; s NULL takes the defaults. MW_OK, MW_EINVAL for threads
 * above MW_THREADS_MAX, MW_ENOMEM. *out is NULL on failure. */
MW_API int mw_decoder_open(mw_decoder **out, const mw_decoder_settings *s);

/*
 * Gives the decoder one packet (the payload without file framing). The first
 * useful packet must be a header; packets before one are dropped with
 * MW_EAGAIN. Packets may be missing or arrive out of order; a missing one
 * only leaves its coefficients at zero. Returns MW_OK, MW_ECORRUPT,
 * MW_EVERSION, MW_ELIMIT or MW_ENOMEM; after an error the decoder is still
 * usable and has dropped only that packet. With threads other than 1, a
 * packet after the header is taken in the background: the error returned
 * may be that of an earlier packet (the oldest not reported yet), and that
 * of this one comes with a later call or mw_decoder_flush.
 */
MW_API int mw_decoder_send_packet(mw_decoder *dec, const uint8_t *data, size_t size);

/* Waits until every packet sent has been taken. Returns MW_OK, or the oldest
 * error of a packet taken in the background that no call has returned yet
 * (that packet was dropped, as mw_decoder_send_packet says); call it again
 * until MW_OK for the others. With threads 1 there is none: MW_OK. */
MW_API int mw_decoder_flush(mw_decoder *dec);

/* Copies the header's description. MW_EAGAIN before a header has arrived. */
MW_API int mw_decoder_get_info(mw_decoder *dec, mw_stream_info *info);

/* Frames, counted from the stream start, that are known and complete: every
 * packet they depend on has arrived. Never decreases, except after reset. */
MW_API uint64_t mw_decoder_frames_complete(const mw_decoder *dec);

/* Frames the decoder knows to exist: total_frames, or what the segments seen so far cover. */
MW_API uint64_t mw_decoder_frames_known(const mw_decoder *dec);

typedef enum mw_frame_mode {
    MW_FRAME_COMPLETE = 0,   /* only a complete frame (the "wait" strategy) */
    MW_FRAME_BEST_EFFORT = 1 /* now, from what has arrived (the "play" strategy) */
} mw_frame_mode;

/*
 * Writes the next frame in display order into xyz (3 * num_vertices floats
 * of the current stream: a header that differs from the one held starts a
 * new stream, whose vertex count may differ, so re-read mw_decoder_get_info
 * after sending a header) and its number into *frame. Returns MW_OK, MW_EAGAIN when the frame is not
 * complete (COMPLETE) or not known yet, MW_EEOF after the last frame of a
 * stream that ended.
 */
MW_API int mw_decoder_get_frame(mw_decoder *dec, mw_frame_mode mode, float *xyz,
                                uint64_t *frame);

/* Moves output to frame; the next get_frame returns it. Frames the decoder
 * has already released (behind the output) cannot be revisited: MW_EINVAL. */
MW_API int mw_decoder_seek(mw_decoder *dec, uint64_t frame);

/* Drops everything but the header, e.g. after a flushing seek, and the
 * errors of packets sent before it that no call has returned yet. */
MW_API void mw_decoder_reset(mw_decoder *dec);

/* Declares that no more packets will come: frames become final as they are. */
MW_API void mw_decoder_end(mw_decoder *dec);

MW_API void mw_decoder_close(mw_decoder **dec);

#ifdef __cplusplus
}
#endif

#endif

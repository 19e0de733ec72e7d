/* The Markdown tables and the JSON file. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <unistd.h>

#include "bench.h"

static const double kg_bounds[] = { 1.0, 0.3, 0.1 };
#define NUM_BOUNDS (sizeof kg_bounds / sizeof kg_bounds[0])

void bench_machine(char *buf, size_t size)
{
    char cpu[256] = "unknown CPU";
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        char line[512];
        while (fgets(line, sizeof line, f)) {
            if (!strncmp(line, "model name", 10)) {
                char *colon = strchr(line, ':');
                if (colon) {
                    colon++;
                    while (*colon == ' ' || *colon == '\t')
                        colon++;
                    snprintf(cpu, sizeof cpu, "%s", colon);
                    cpu[strcspn(cpu, "\n")] = '\0';
                }
                break;
            }
        }
        fclose(f);
    }
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    struct utsname u;
    char os[200] = "unknown OS";
    if (uname(&u) == 0)
        snprintf(os, sizeof os, "%s %s %s", u.sysname, u.release, u.machine);
    snprintf(buf, size, "%s, %ld cores online, %s", cpu, cores, os);
}

/* Distinct codec names over the rows, in first-seen order. */
static size_t codec_names(const bench_report *rep, const char **names, size_t max)
{
    size_t n = 0;
    for (size_t i = 0; i < rep->num_rows; i++) {
        const char *c = rep->rows[i].config.codec->name;
        size_t k;
        for (k = 0; k < n; k++)
            if (!strcmp(names[k], c))
                break;
        if (k == n && n < max)
            names[n++] = c;
    }
    return n;
}

/* v by fmt (one conversion, with text around it, as " %.3g |"); a value
 * that is not finite is written as "∞" or "n/a" in its place, the text
 * around it kept. */
static void md_num(FILE *f, const char *fmt, double v)
{
    if (isfinite(v)) {
        fprintf(f, fmt, v);
        return;
    }
    const char *conv = strchr(fmt, '%');
    size_t spec = conv ? strspn(conv + 1, "0123456789.-+# lh") + 2 : 0;
    fprintf(f, "%.*s%s%s", conv ? (int)(conv - fmt) : 0, fmt, isinf(v) ? "∞" : "n/a",
            conv ? conv + spec : "");
}

/* The smallest configuration of codec on in whose KG error meets bound,
 * or NULL. */
static const bench_row *smallest_within(const bench_report *rep, const bench_input *in,
                                        const char *codec, double bound)
{
    const bench_row *best = NULL;
    for (size_t i = 0; i < rep->num_rows; i++) {
        const bench_row *r = &rep->rows[i];
        if (r->input != in || strcmp(r->config.codec->name, codec) || !r->result.ok ||
            !(r->result.kg <= bound))
            continue;
        if (!best || r->result.bpfv < best->result.bpfv)
            best = r;
    }
    return best;
}

/* The configuration of codec on in with the lowest KG error, or NULL. */
static const bench_row *most_accurate(const bench_report *rep, const bench_input *in,
                                      const char *codec)
{
    const bench_row *best = NULL;
    for (size_t i = 0; i < rep->num_rows; i++) {
        const bench_row *r = &rep->rows[i];
        if (r->input == in && !strcmp(r->config.codec->name, codec) && r->result.ok &&
            (!best || r->result.kg < best->result.kg))
            best = r;
    }
    return best;
}

/* Speed of every codec side by side, at the configuration the bounds
 * table names for the tightest bound (or, for a codec that never meets
 * it, its most accurate one), with each decoder's speed as a multiple of
 * meshwave's on the same input. */
static void write_speed_table(FILE *f, const bench_report *rep, const char *const *names,
                              size_t nn)
{
    double bound = kg_bounds[NUM_BOUNDS - 1];
    fprintf(f, "## Speed against every codec\n\n");
    fprintf(f, "Each codec at its smallest configuration with KG ≤ %g%% (else its most "
               "accurate one, marked *); M vertex-frames/s, timed as the first lines "
               "say.\n\n",
            bound);
    fprintf(f, "| input | codec | setting | bpfv | KG %% | enc MVF/s | dec MVF/s | dec / meshwave's |\n");
    fprintf(f, "|---|---|---|--:|--:|--:|--:|--:|\n");
    for (size_t ii = 0; ii < rep->num_inputs; ii++) {
        const bench_input *in = rep->inputs[ii];
        const bench_row *pick[32] = {0};
        int fallback[32] = {0};
        double ref = NAN;
        for (size_t c = 0; c < nn && c < 32; c++) {
            pick[c] = smallest_within(rep, in, names[c], bound);
            if (!pick[c]) {
                pick[c] = most_accurate(rep, in, names[c]);
                fallback[c] = 1;
            }
            if (pick[c] && !strcmp(names[c], "meshwave"))
                ref = pick[c]->result.dec_mvfps;
        }
        for (size_t c = 0; c < nn && c < 32; c++) {
            const bench_row *r = pick[c];
            if (!r)
                continue;
            fprintf(f, "| %s | %s | %s%s | %.3f |", in->name, names[c], r->config.setting,
                    fallback[c] ? " *" : "", r->result.bpfv);
            md_num(f, " %.4g |", r->result.kg);
            md_num(f, " %.3g |", r->result.enc_mvfps);
            md_num(f, " %.3g |", r->result.dec_mvfps);
            md_num(f, " %.2f |\n", r->result.dec_mvfps / ref);
        }
    }
    fprintf(f, "\n");
}

void bench_write_markdown(FILE *f, const bench_report *rep, const bench_options *o,
                          const char *command)
{
    char machine[512];
    bench_machine(machine, sizeof machine);
    fprintf(f, "# meshwave-bench\n\n");
    fprintf(f, "- command: `%s`\n", command);
    if (o->threads != 1)
        fprintf(f, "- machine: %s; meshwave with --threads %u, every other codec on one "
                   "thread\n", machine, o->threads);
    else
        fprintf(f, "- machine: %s; every codec on one thread\n", machine);
    fprintf(f, "- meshwave %s (format %d); peers: %s\n", mw_version_string(), MW_FORMAT_VERSION,
            bench_peer_versions());
    if (o->threads != 1)
        fprintf(f, "- timings: wall-clock time, meshwave with --threads %u, median of %d run%s; "
                   "startup delay %.3g s for the stall-free rate; time to frame 0 at %.6g kbit/s\n\n",
                o->threads, o->runs, o->runs == 1 ? "" : "s", o->startup_s, o->bandwidth_kbps);
    else
        fprintf(f, "- timings: CPU time (user + system) of one thread, median of %d run%s; startup delay %.3g s for the stall-free rate; "
                   "time to frame 0 at %.6g kbit/s\n\n",
                o->runs, o->runs == 1 ? "" : "s", o->startup_s, o->bandwidth_kbps);

    const char *names[32];
    size_t nn = codec_names(rep, names, 32);
    fprintf(f, "## Smallest bpfv reaching a KG error bound\n\n");
    fprintf(f, "Positions-only bpfv of the smallest measured configuration whose KG error "
               "meets the bound; nothing is interpolated, and \"—\" means no measured "
               "configuration meets it.\n\n");
    fprintf(f, "| input | codec |");
    for (size_t b = 0; b < NUM_BOUNDS; b++)
        fprintf(f, " KG ≤ %g%% |", kg_bounds[b]);
    fprintf(f, "\n|---|---|");
    for (size_t b = 0; b < NUM_BOUNDS; b++)
        fprintf(f, "---|");
    fprintf(f, "\n");
    for (size_t ii = 0; ii < rep->num_inputs; ii++) {
        const bench_input *in = rep->inputs[ii];
        for (size_t c = 0; c < nn; c++) {
            int any = 0;
            for (size_t i = 0; i < rep->num_rows; i++)
                if (rep->rows[i].input == in && !strcmp(rep->rows[i].config.codec->name, names[c]))
                    any = 1;
            if (!any)
                continue;
            fprintf(f, "| %s | %s |", in->name, names[c]);
            for (size_t b = 0; b < NUM_BOUNDS; b++) {
                const bench_row *best = smallest_within(rep, in, names[c], kg_bounds[b]);
                if (best)
                    fprintf(f, " %.3f (%s) |", best->result.bpfv, best->config.setting);
                else
                    fprintf(f, " — |");
            }
            fprintf(f, "\n");
        }
    }
    fprintf(f, "\n");
    write_speed_table(f, rep, names, nn);

    for (size_t ii = 0; ii < rep->num_inputs; ii++) {
        const bench_input *in = rep->inputs[ii];
        const mw_anim *a = &in->anim;
        fprintf(f, "## %s\n\n", in->name);
        fprintf(f, "%s: %u vertices, %u triangles, %u frames at %.6g fps, bbox diagonal %.6g; "
                   "raw float32 is 96 bpfv (%.1f MiB); zstd runs at level %d here.\n\n",
                in->source, a->num_vertices, a->num_triangles, a->num_frames, in->fps, in->diag,
                (double)a->num_vertices * a->num_frames * 12.0 / 1048576.0, in->zstd_level);
        fprintf(f, "| codec | setting | bytes | bpfv | bpfv all | KG %% | RMSE/diag | max/diag "
                   "| enc MVF/s | dec MVF/s | peak RSS MiB | enc +MiB | dec +MiB "
                   "| frame 0 bytes | frame 0 ms | stall-free kbit/s | stall-free all |\n");
        fprintf(f, "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n");
        for (size_t i = 0; i < rep->num_rows; i++) {
            const bench_row *row = &rep->rows[i];
            if (row->input != in)
                continue;
            const bench_result *r = &row->result;
            fprintf(f, "| %s | %s |", row->config.codec->name, row->config.setting);
            if (!r->ok) {
                fprintf(f, " failed: %s |||||||||||||||\n", r->error);
                continue;
            }
            fprintf(f, " %llu | %.4f | %.4f |", (unsigned long long)r->bytes_total, r->bpfv,
                    r->bpfv_all);
            md_num(f, " %.4g |", r->kg);
            md_num(f, " %.3g |", r->rmse_diag);
            md_num(f, " %.3g |", r->max_diag);
            md_num(f, " %.3g |", r->enc_mvfps);
            md_num(f, " %.3g |", r->dec_mvfps);
            md_num(f, " %.1f |", r->peak_rss_mib);
            md_num(f, " %.1f |", r->enc_mem_mib);
            md_num(f, " %.1f |", r->dec_mem_mib);
            fprintf(f, " %llu |", (unsigned long long)r->first_frame_bytes);
            md_num(f, " %.1f |", r->first_frame_ms);
            md_num(f, " %.1f |", r->stallfree_kbps);
            md_num(f, " %.1f |", r->stallfree_all_kbps);
            fprintf(f, "\n");
        }
        fprintf(f, "\n");
    }
    fprintf(f, "bpfv counts positions only: meshwave without the header's coded triangles "
               "(read from the header as doc/format.md lays it out), Draco without an "
               "estimate of its per-frame connectivity (a frame with all vertices at one "
               "point); \"bpfv all\" counts every byte. The stall-free rate counts positions "
               "the same way, \"stall-free all\" every byte. doc/bench.md explains every "
               "column.\n");
}

static void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

static void json_num(FILE *f, const char *key, double v, int comma)
{
    fprintf(f, "\"%s\": ", key);
    if (isfinite(v))
        fprintf(f, "%.9g", v);
    else
        fprintf(f, "null");
    if (comma)
        fprintf(f, ", ");
}

int bench_write_json(FILE *f, const bench_report *rep, const bench_options *o,
                     const char *command)
{
    char machine[512];
    bench_machine(machine, sizeof machine);
    fprintf(f, "{\n  \"tool\": \"meshwave-bench\", \"meshwave\": ");
    json_str(f, mw_version_string());
    fprintf(f, ", \"format_version\": %d,\n  \"command\": ", MW_FORMAT_VERSION);
    json_str(f, command);
    fprintf(f, ",\n  \"machine\": ");
    json_str(f, machine);
    fprintf(f, ",\n  \"peers\": ");
    json_str(f, bench_peer_versions());
    fprintf(f, ",\n  \"runs\": %d, \"threads\": %u, ", o->runs, o->threads);
    json_num(f, "startup_s", o->startup_s, 1);
    json_num(f, "bandwidth_kbps", o->bandwidth_kbps, 0);
    fprintf(f, ",\n  \"kg_bounds\": [1, 0.3, 0.1],\n  \"inputs\": [\n");
    for (size_t ii = 0; ii < rep->num_inputs; ii++) {
        const bench_input *in = rep->inputs[ii];
        const mw_anim *a = &in->anim;
        fprintf(f, "    {\"name\": ");
        json_str(f, in->name);
        fprintf(f, ", \"source\": ");
        json_str(f, in->source);
        fprintf(f, ", \"vertices\": %u, \"triangles\": %u, \"frames\": %u, ", a->num_vertices,
                a->num_triangles, a->num_frames);
        json_num(f, "fps", in->fps, 1);
        json_num(f, "diag", in->diag, 1);
        fprintf(f, "\"zstd_level\": %d,\n     \"results\": [\n", in->zstd_level);
        int first = 1;
        for (size_t i = 0; i < rep->num_rows; i++) {
            const bench_row *row = &rep->rows[i];
            if (row->input != in)
                continue;
            const bench_result *r = &row->result;
            fprintf(f, "%s      {\"codec\": ", first ? "" : ",\n");
            first = 0;
            json_str(f, row->config.codec->name);
            fprintf(f, ", \"family\": ");
            json_str(f, row->config.codec->family);
            fprintf(f, ", \"setting\": ");
            json_str(f, row->config.setting);
            fprintf(f, ", ");
            json_num(f, "param", row->config.param, 1);
            fprintf(f, "\"lossless\": %s, \"streaming\": %s, \"ok\": %s",
                    row->config.codec->lossless ? "true" : "false",
                    row->config.codec->whole_file ? "false" : "true", r->ok ? "true" : "false");
            if (!r->ok) {
                fprintf(f, ", \"error\": ");
                json_str(f, r->error);
                fprintf(f, "}");
                continue;
            }
            fprintf(f, ",\n       \"bytes\": %llu, \"bytes_positions\": %llu, "
                       "\"topology_bytes\": %llu, \"topology_exact\": %s, \"units\": %llu, ",
                    (unsigned long long)r->bytes_total, (unsigned long long)r->bytes_positions,
                    (unsigned long long)r->topology_bytes, r->topology_exact ? "true" : "false",
                    (unsigned long long)r->units);
            json_num(f, "bpfv", r->bpfv, 1);
            json_num(f, "bpfv_all", r->bpfv_all, 1);
            fprintf(f, "\n       ");
            json_num(f, "kg", r->kg, 1);
            json_num(f, "rmse_diag", r->rmse_diag, 1);
            json_num(f, "max_diag", r->max_diag, 1);
            fprintf(f, "\n       ");
            json_num(f, "enc_s", r->enc_s, 1);
            json_num(f, "dec_s", r->dec_s, 1);
            json_num(f, "enc_wall_s", r->enc_wall_s, 1);
            json_num(f, "dec_wall_s", r->dec_wall_s, 1);
            json_num(f, "enc_mvfps", r->enc_mvfps, 1);
            json_num(f, "dec_mvfps", r->dec_mvfps, 1);
            fprintf(f, "\"runs\": %d,\n       ", r->runs);
            json_num(f, "peak_rss_mib", r->peak_rss_mib, 1);
            json_num(f, "enc_mem_mib", r->enc_mem_mib, 1);
            json_num(f, "dec_mem_mib", r->dec_mem_mib, 1);
            fprintf(f, "\n       \"first_frame_bytes\": %llu, ",
                    (unsigned long long)r->first_frame_bytes);
            json_num(f, "first_frame_ms", r->first_frame_ms, 1);
            json_num(f, "stallfree_kbps", r->stallfree_kbps, 1);
            json_num(f, "stallfree_all_kbps", r->stallfree_all_kbps, 1);
            fprintf(f, "\"stallfree_frame\": %llu, \"stallfree_bytes\": %llu, ",
                    (unsigned long long)r->stallfree_frame,
                    (unsigned long long)r->stallfree_bytes);
            fprintf(f, "\"schedule_mismatch\": %llu, \"frames_decoded\": %llu",
                    (unsigned long long)r->schedule_mismatch,
                    (unsigned long long)r->frames_decoded);
            if (row->config.codec->family && !strcmp(row->config.codec->family, "draco")) {
                fprintf(f, ", ");
                json_num(f, "constant_frame_bytes", r->extra, 0);
            }
            fprintf(f, "}");
        }
        fprintf(f, "\n     ]}%s\n", ii + 1 < rep->num_inputs ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
    return ferror(f) ? -1 : 0;
}

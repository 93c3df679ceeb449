/* A C host of the GAIT runtime, as an engine plugin would use it: load scenes, ask for
 * an aesthetic camera tour and five shots, print them, and write each keyframe's view
 * as a PNG.
 *
 *   cc -std=c99 gait_host.c -I plugin-api/include -L target/release -lgait -o gait_host
 *   ./gait_host [--quick | --tiny] [--policy DIR] OUT_DIR SCENE...   (SCENE: a .gltf/.usd path or builtin:NAME)
 *
 * --quick plans with a small CMA-ES budget, few shot samples and 64-pixel aesthetic views
 * (for tests); without it GAIT's popsize 100 and 240-pixel views. --policy rolls out a trained policy (policy.onnx + policy.json in
 * DIR, used on any scene) instead of planning with CMA-ES. --tiny is the least work that
 * still makes every call (for memcheck, under which the renderer and the networks run 70
 * to 120 times slower): a CMA-ES tour of 4 views a step (the policy, if given, is loaded and freed
 * but not rolled out), one keyframe rendered, two shots from 8 samples.
 * Exit status 0 on success; on any failure the library's message goes to stderr. */

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait.h"

#define CHECK(call)                                                               \
    do {                                                                          \
        GaitStatus status_ = (call);                                              \
        if (status_ != GAIT_STATUS_OK) {                                          \
            fprintf(stderr, "%s failed (%d): %s\n", #call, (int)status_, gait_last_error()); \
            exit(1);                                                              \
        }                                                                         \
    } while (0)

/* ---- A minimal PNG writer: stored (uncompressed) deflate blocks, CRC-32, Adler-32. */

static uint32_t crc_table[256];

static void crc_init(void) {
    for (uint32_t n = 0; n < 256; n++) {
        uint32_t c = n;
        for (int k = 0; k < 8; k++) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}

static uint32_t crc_update(uint32_t crc, const uint8_t *buf, size_t len) {
    for (size_t i = 0; i < len; i++) crc = crc_table[(crc ^ buf[i]) & 0xff] ^ (crc >> 8);
    return crc;
}

static void put_u32(uint8_t *p, uint32_t v) {
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}

static void write_chunk(FILE *f, const char *type, const uint8_t *data, uint32_t len) {
    uint8_t head[8];
    put_u32(head, len);
    memcpy(head + 4, type, 4);
    fwrite(head, 1, 8, f);
    if (len) fwrite(data, 1, len, f);
    uint32_t crc = crc_update(0xffffffffu, (const uint8_t *)type, 4);
    crc = crc_update(crc, data, len) ^ 0xffffffffu;
    uint8_t tail[4];
    put_u32(tail, crc);
    fwrite(tail, 1, 4, f);
}

static int write_png(const char *path, const uint8_t *rgba, uint32_t w, uint32_t h) {
    size_t raw_len = (size_t)h * (1 + (size_t)w * 4);
    size_t blocks = raw_len / 65535 + 1;
    size_t z_len = 2 + raw_len + blocks * 5 + 4;
    uint8_t *raw = malloc(raw_len), *z = malloc(z_len);
    if (!raw || !z) { free(raw); free(z); return -1; }
    for (uint32_t y = 0; y < h; y++) {
        raw[y * (1 + (size_t)w * 4)] = 0; /* filter: none */
        memcpy(raw + y * (1 + (size_t)w * 4) + 1, rgba + (size_t)y * w * 4, (size_t)w * 4);
    }
    size_t o = 0;
    z[o++] = 0x78; z[o++] = 0x01;
    uint32_t a = 1, b = 0;
    for (size_t i = 0; i < raw_len; i++) { a = (a + raw[i]) % 65521; b = (b + a) % 65521; }
    for (size_t pos = 0; pos < raw_len || pos == 0;) {
        size_t n = raw_len - pos > 65535 ? 65535 : raw_len - pos;
        z[o++] = (uint8_t)(pos + n >= raw_len); /* BFINAL on the last block, BTYPE 00 */
        z[o++] = (uint8_t)n; z[o++] = (uint8_t)(n >> 8);
        z[o++] = (uint8_t)~n; z[o++] = (uint8_t)(~n >> 8);
        memcpy(z + o, raw + pos, n);
        o += n; pos += n;
        if (n == 0) break;
    }
    put_u32(z + o, (b << 16) | a); o += 4;
    FILE *f = fopen(path, "wb");
    if (!f) { free(raw); free(z); return -1; }
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    fwrite(sig, 1, 8, f);
    uint8_t ihdr[13];
    put_u32(ihdr, w); put_u32(ihdr + 4, h);
    ihdr[8] = 8; ihdr[9] = 6; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0; /* 8-bit RGBA */
    write_chunk(f, "IHDR", ihdr, 13);
    write_chunk(f, "IDAT", z, (uint32_t)o);
    write_chunk(f, "IEND", NULL, 0);
    int ok = fclose(f) == 0 ? 0 : -1;
    free(raw); free(z);
    return ok;
}

/* ---- The host. */

static void print_pose(const GaitPose *p) {
    printf("(%.3f, %.3f, %.3f) m, yaw %.1f deg, pitch %.1f deg", p->x, p->y, p->z, p->yaw * 57.29578f, p->pitch * 57.29578f);
}

/* How much work a run does: GAIT's budgets, --quick's, or --tiny's. */
enum Budget { BUDGET_FULL, BUDGET_QUICK, BUDGET_TINY };

static void run_scene(GaitRuntime *rt, const char *spec, const char *out_dir, int scene_index, enum Budget budget, const GaitPolicy *policy) {
    GaitScene *scene = NULL;
    CHECK(gait_scene_load(rt, spec, &scene));
    GaitSceneInfo info;
    memset(&info, 0, sizeof info);
    info.struct_size = sizeof info;
    CHECK(gait_scene_info(scene, &info));
    printf("scene %s: %u meshes, %llu triangles, fingerprint %.16s\n", spec, info.mesh_count, (unsigned long long)info.triangle_count, info.fingerprint);

    GaitTourRequest req;
    memset(&req, 0, sizeof req);
    req.struct_size = sizeof req;
    req.seed = 7;
    req.planner_mode = GAIT_PLANNER_MODE_DEFAULT; /* greedy CMA-ES */
    if (budget == BUDGET_QUICK) { req.popsize = 8; req.generations = 2; req.start_candidates = 8; }
    if (budget == BUDGET_TINY) { req.popsize = 4; req.generations = 1; req.start_candidates = 2; req.no_policy = 1; }
    req.policy = budget == BUDGET_TINY ? NULL : policy; /* NULL: the built-in policy, or CMA-ES */
    req.remember = 1; /* the next tour on this scene will keep away from this one's end */
    GaitTour *tour = NULL;
    CHECK(gait_suggest_tour(rt, scene, &req, &tour));
    GaitTourInfo tinfo;
    memset(&tinfo, 0, sizeof tinfo);
    tinfo.struct_size = sizeof tinfo;
    CHECK(gait_tour_info(tour, &tinfo));
    printf("tour: %u keyframes, %u frames over %.1f s, return %.3f\n", tinfo.keyframe_count, tinfo.frame_count, tinfo.duration_s, tinfo.total_return);

    enum { W = 160, H = 120 };
    uint8_t *rgba = malloc(W * H * 4);
    if (!rgba) exit(1);
    uint32_t rendered = budget == BUDGET_TINY ? 1 : tinfo.keyframe_count;
    for (uint32_t i = 0; i < tinfo.keyframe_count; i++) {
        GaitKeyframe k;
        memset(&k, 0, sizeof k);
        k.struct_size = sizeof k;
        CHECK(gait_tour_keyframe(tour, i, &k));
        printf("keyframe %2u t=%.2fs A=%.3f S=%.3f D=%.3f r=%+.3f ", i, k.time_s, k.aesthetic, k.smoothness, k.diversity, k.reward);
        print_pose(&k.pose);
        printf("\n");
        if (i >= rendered) continue;
        CHECK(gait_render_view(scene, &k.pose, W, H, 0.0f, rgba, W * H * 4));
        char path[4096];
        snprintf(path, sizeof path, "%s/scene%d_keyframe%02u.png", out_dir, scene_index, i);
        if (write_png(path, rgba, W, H) != 0) { fprintf(stderr, "cannot write %s\n", path); exit(1); }
    }
    GaitPose mid;
    CHECK(gait_tour_sample(tour, tinfo.duration_s / 2, &mid));
    printf("halfway: ");
    print_pose(&mid);
    printf("\n");
    free(rgba);
    CHECK(gait_tour_free(tour));

    uint32_t n_excl = 0;
    CHECK(gait_exclusion_count(scene, &n_excl));
    printf("exclusions after the tour: %u\n", n_excl);

    GaitShotsRequest sreq;
    memset(&sreq, 0, sizeof sreq);
    sreq.struct_size = sizeof sreq;
    sreq.k = budget == BUDGET_TINY ? 2 : 5;
    sreq.seed = 7;
    if (budget == BUDGET_QUICK) sreq.samples = policy ? 16 : 64;
    if (budget == BUDGET_TINY) sreq.samples = 8;
    GaitShots *shots = NULL;
    CHECK(gait_suggest_shots(rt, scene, &sreq, &shots));
    uint32_t count = 0;
    CHECK(gait_shots_count(shots, &count));
    for (uint32_t i = 0; i < count; i++) {
        GaitShot s;
        memset(&s, 0, sizeof s);
        s.struct_size = sizeof s;
        CHECK(gait_shot(shots, i, &s));
        printf("shot %u score=%.3f ", i, s.score);
        print_pose(&s.pose);
        printf("\n");
    }
    CHECK(gait_shots_free(shots));
    CHECK(gait_exclusion_clear(scene));
    CHECK(gait_scene_free(scene));
}

int main(int argc, char **argv) {
    enum Budget budget = BUDGET_FULL;
    int first = 1;
    const char *policy_dir = NULL;
    for (;;) {
        if (first < argc && strcmp(argv[first], "--quick") == 0) { budget = BUDGET_QUICK; first += 1; }
        else if (first < argc && strcmp(argv[first], "--tiny") == 0) { budget = BUDGET_TINY; first += 1; }
        else if (first + 1 < argc && strcmp(argv[first], "--policy") == 0) { policy_dir = argv[first + 1]; first += 2; }
        else break;
    }
    if (argc - first < 2) {
        fprintf(stderr, "usage: %s [--quick | --tiny] [--policy DIR] OUT_DIR SCENE...\n", argv[0]);
        return 2;
    }
    crc_init();
    printf("gait %s, ABI %u\n", gait_version(), gait_abi_version());
    GaitRuntimeConfig config;
    memset(&config, 0, sizeof config);
    config.struct_size = sizeof config;
    config.abi_version = GAIT_ABI_VERSION;
    if (budget != BUDGET_FULL) config.aesthetic_size = 64;
    GaitRuntime *rt = NULL;
    CHECK(gait_runtime_create(&config, &rt));
    GaitPolicy *policy = NULL;
    if (policy_dir) CHECK(gait_policy_load(rt, policy_dir, 1, &policy));
    for (int i = first + 1; i < argc; i++) run_scene(rt, argv[i], argv[first], i - first - 1, budget, policy);
    if (policy) CHECK(gait_policy_free(policy));
    CHECK(gait_runtime_destroy(rt));
    return 0;
}

/* A moving subject through the C ABI, as a C host would film one: the built-in figure
 * walks a seeded path across builtin:apartment, an orbit shot follows it, every frame is
 * read back and checked (no frame cuts the figure, the measures are sane), the shot is
 * exported, and a bad mode, an unknown subject and a bad figure are refused by name.
 * Then a shot in a learned style (gait_imitate): bad requests and models are refused by
 * name, the built-in model answers (or says there is none), and with a trained model
 * folder the figure is filmed in each style the model knows, read back through the
 * follow calls and exported. Compiled and run by tests/c_host.rs.
 *
 *   ./follow OUT_DIR [--no-frames] [--style-model DIR]
 *       --no-frames: the export without frames and MP4, for memcheck
 *       --style-model DIR: a style model folder (style_model.onnx + style_model.json);
 *                          without it the learned-style shot itself is skipped
 *
 * Exit status 0 when every check passes; otherwise the failed check and the library's
 * message go to stderr. */

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait.h"

#define CHECK(call)                                                                          \
    do {                                                                                     \
        GaitStatus status_ = (call);                                                         \
        if (status_ != GAIT_STATUS_OK) {                                                     \
            fprintf(stderr, "%s failed (%d): %s\n", #call, (int)status_, gait_last_error()); \
            exit(1);                                                                         \
        }                                                                                    \
    } while (0)

#define EXPECT(cond)                                                         \
    do {                                                                     \
        if (!(cond)) {                                                       \
            fprintf(stderr, "check failed: %s (line %d)\n", #cond, __LINE__); \
            exit(1);                                                         \
        }                                                                    \
    } while (0)

/* `call` returns `status` and its message contains `text`. */
#define EXPECT_ERROR(call, status, text)                                                                   \
    do {                                                                                                   \
        GaitStatus status_ = (call);                                                                       \
        if (status_ != (status) || strstr(gait_last_error(), (text)) == NULL) {                            \
            fprintf(stderr, "%s: expected %s with \"%s\", got %d: %s\n", #call, #status, (text), (int)status_, \
                    gait_last_error());                                                                    \
            exit(1);                                                                                       \
        }                                                                                                  \
    } while (0)

static GaitFollowRequest follow_request(GaitShotMode mode) {
    GaitFollowRequest req;
    memset(&req, 0, sizeof req); /* every field 0 / NULL: the defaults */
    req.struct_size = sizeof req;
    req.mode = mode;
    return req;
}

static GaitFigureDesc walking_figure(void) {
    GaitFigureDesc figure;
    memset(&figure, 0, sizeof figure);
    figure.struct_size = sizeof figure;
    figure.gait = GAIT_FIGURE_GAIT_WALK;
    figure.seed = 0; /* a seeded walk across the floor: no path_points */
    return figure;
}

static int finite_pose(GaitPose p) {
    return isfinite(p.x) && isfinite(p.y) && isfinite(p.z) && isfinite(p.yaw) && isfinite(p.pitch) && fabsf(p.pitch) <= GAIT_MAX_PITCH;
}

static GaitImitateRequest imitate_request(GaitStyle style) {
    GaitImitateRequest req;
    memset(&req, 0, sizeof req); /* 0 / NULL: the defaults ... */
    req.struct_size = sizeof req;
    req.style = style;
    req.framing_assist = -1.0f; /* ... and a negative framing_assist (0 is no assist) */
    return req;
}

/* Films the figure of `scene` for 3 s in every style `model` knows, reads each shot back
 * through the follow calls, and exports the first into `dir`. */
static void learned_shots(GaitScene *scene, const char *model_dir, const char *dir) {
    GaitStyleModel *model = NULL;
    CHECK(gait_style_model_load(model_dir, &model));
    GaitStyleModelInfo mi;
    memset(&mi, 0, sizeof mi);
    mi.struct_size = sizeof mi;
    CHECK(gait_style_model_info(model, &mi));
    printf("style model: %u styles, %u past and %u future steps at %.0f Hz\n", mi.style_count, mi.past_steps, mi.future_steps, mi.step_hz);
    EXPECT(mi.struct_size == sizeof mi && mi.style_count >= 1 && mi.style_mask != 0 && mi.step_hz == 8.0f);
    int exported = 0;
    for (uint32_t k = 0; k < mi.style_count; k++) {
        char name[16];
        CHECK(gait_style_model_style_name(model, k, name, sizeof name));
        static const char *const ids[] = {"follow", "side", "lead", "orbit", "zoom-out", "rise"};
        uint32_t style = 0;
        while (style < 6 && strcmp(ids[style], name) != 0) {
            style++;
        }
        EXPECT(style < 6 && (mi.style_mask & (1u << style)) != 0);
        GaitImitateRequest req = imitate_request((GaitStyle)style);
        req.duration_s = 3.0f;
        GaitFollow *shot = NULL;
        CHECK(gait_imitate(scene, &req, model, &shot));
        GaitFollowInfo info;
        memset(&info, 0, sizeof info);
        info.struct_size = sizeof info;
        CHECK(gait_follow_info(shot, &info));
        GaitImitationInfo im;
        memset(&im, 0, sizeof im);
        im.struct_size = sizeof im;
        CHECK(gait_follow_imitation_info(shot, &im));
        printf("learned %s of figure: %u frames at %.0f fps, %u network steps (%u warm-start, %u corrected), framing assist %.2f\n", name, info.frame_count,
               info.fps, im.step_count, im.warm_steps, im.corrected_steps, im.framing_assist);
        EXPECT(info.frame_count == 3 * 24 + 1 && info.fps == 24.0f && info.duration_s == 3.0f);
        EXPECT(im.struct_size == sizeof im && im.style == style && im.motion == GAIT_STEP_MOTION_FLOW && im.step_count == 3 * 8 + 1);
        EXPECT(im.warm_steps >= 1 && im.warm_steps <= mi.past_steps && im.corrected_steps < im.step_count && im.framing_assist == 0.3f);
        GaitPose *poses = malloc(info.frame_count * sizeof *poses);
        EXPECT(poses != NULL);
        CHECK(gait_follow_poses(shot, poses, info.frame_count));
        for (uint32_t i = 0; i < info.frame_count; i++) {
            EXPECT(finite_pose(poses[i]));
        }
        free(poses);
        if (!exported) {
            GaitFollowExportOptions options;
            memset(&options, 0, sizeof options);
            options.struct_size = sizeof options;
            options.no_frames = 1;
            options.force = 1;
            CHECK(gait_follow_export(shot, dir, &options, NULL));
            exported = 1;
        }
        CHECK(gait_follow_free(shot));
    }
    CHECK(gait_style_model_free(model));
    EXPECT_ERROR(gait_style_model_free(model), GAIT_STATUS_INVALID_HANDLE, "not valid");
}

int main(int argc, char **argv) {
    int no_frames = 0, usage = argc < 2;
    const char *style_model = NULL;
    for (int i = 2; i < argc && !usage; i++) {
        if (strcmp(argv[i], "--no-frames") == 0) {
            no_frames = 1;
        } else if (strcmp(argv[i], "--style-model") == 0 && i + 1 < argc) {
            style_model = argv[++i];
        } else {
            usage = 1;
        }
    }
    if (usage) {
        fprintf(stderr, "usage: %s OUT_DIR [--no-frames] [--style-model DIR]\n", argv[0]);
        return 2;
    }
    EXPECT(gait_abi_version() == GAIT_ABI_VERSION && GAIT_ABI_VERSION >= 9);
    GaitRuntimeConfig config;
    memset(&config, 0, sizeof config);
    config.struct_size = sizeof config;
    config.abi_version = GAIT_ABI_VERSION;
    GaitRuntime *rt = NULL;
    CHECK(gait_runtime_create(&config, &rt));

    /* The apartment with the figure in it, added before the scene is prepared. */
    GaitSceneBuilder *builder = NULL;
    CHECK(gait_scene_begin_load(rt, "builtin:apartment", &builder));
    GaitFigureDesc bad = walking_figure();
    bad.gait = 9;
    EXPECT_ERROR(gait_scene_add_figure(builder, &bad), GAIT_STATUS_INVALID_ARGUMENT, "figure->gait is 9");
    GaitFigureDesc figure = walking_figure();
    CHECK(gait_scene_add_figure(builder, &figure)); /* the refusal left the builder usable */
    GaitScene *scene = NULL;
    CHECK(gait_scene_end(builder, &scene));

    /* An orbit of the walking figure, mode by its enum value. */
    GaitFollowRequest req = follow_request(GAIT_SHOT_MODE_ORBIT);
    GaitFollow *shot = NULL;
    CHECK(gait_follow(scene, &req, &shot));
    GaitFollowInfo info;
    memset(&info, 0, sizeof info);
    info.struct_size = sizeof info;
    CHECK(gait_follow_info(shot, &info));
    GaitFollowMetrics m;
    memset(&m, 0, sizeof m);
    m.struct_size = sizeof m;
    CHECK(gait_follow_metrics(shot, &m));
    char name[32];
    CHECK(gait_follow_subject_name(shot, name, sizeof name));
    printf("orbit of %s: %u frames at %.0f fps (%.2f s), distance %.2f m, height %.2f m\n", name, info.frame_count, info.fps, info.duration_s,
           info.distance_m, info.height_m);
    printf("framing error mean %.4f p95 %.4f, cut %u, occluded %u (longest %.2f s), jerk p95 %.2f, clearance %.3f m, subject %.3f m, top speed %.2f m/s, score %.3f\n",
           m.framing_error_mean, m.framing_error_p95, m.cut_frames, m.occluded_frames, m.longest_occlusion_s, m.jerk_p95, m.min_clearance_m,
           m.min_subject_distance_m, m.max_speed_mps, m.framing_score_mean);
    EXPECT(strcmp(name, "figure") == 0 && info.subject_name_len == strlen(name));
    EXPECT(info.struct_size == sizeof info && info.mode == GAIT_SHOT_MODE_ORBIT && info.side == GAIT_SHOT_SIDE_LEFT);
    EXPECT(info.fps == 24.0f && info.duration_s >= 2.0f && info.duration_s <= 10.0f);
    EXPECT(info.frame_count == (uint32_t)lroundf(info.duration_s * info.fps) + 1);
    EXPECT(m.struct_size == sizeof m);
    EXPECT(m.cut_frames == 0);
    /* Walls and furniture hide the figure at times as the camera circles it: some frames. */
    EXPECT(m.occluded_frames < info.frame_count / 2 && m.longest_occlusion_s < info.duration_s / 2.0f);
    EXPECT(m.framing_error_mean >= 0.0f && m.framing_error_mean <= m.framing_error_p95 && m.framing_error_p95 < 0.25f);
    EXPECT(m.framing_score_mean > 0.0f && m.framing_score_mean <= 1.0f);
    EXPECT(m.min_clearance_m > 0.0f && m.min_subject_distance_m >= 0.8f - 1e-3f);
    EXPECT(m.max_speed_mps > 0.0f && m.max_speed_mps <= 3.0f + 1e-3f);
    EXPECT(isfinite(m.jerk_mean) && isfinite(m.jerk_p95) && m.planning_s > 0.0);

    /* Every frame: the pose in bulk and one by one, the times increasing. */
    GaitPose *poses = malloc(info.frame_count * sizeof *poses);
    float *times = malloc(info.frame_count * sizeof *times);
    EXPECT(poses != NULL && times != NULL);
    CHECK(gait_follow_poses(shot, poses, info.frame_count));
    CHECK(gait_follow_times(shot, times, info.frame_count));
    for (uint32_t i = 0; i < info.frame_count; i++) {
        GaitFollowFrame f;
        memset(&f, 0, sizeof f);
        f.struct_size = sizeof f;
        CHECK(gait_follow_frame(shot, i, &f));
        if (!finite_pose(f.pose) || memcmp(&f.pose, &poses[i], sizeof f.pose) != 0 || f.time_s != times[i] || f.cut != 0 || !f.has_center) {
            fprintf(stderr, "frame %u: pose (%f %f %f %f %f) time %f cut %u center %u\n", i, f.pose.x, f.pose.y, f.pose.z, f.pose.yaw, f.pose.pitch,
                    f.time_s, f.cut, f.has_center);
            return 1;
        }
        EXPECT(i == 0 || times[i] > times[i - 1]);
        EXPECT(f.visible >= 0.0f && f.visible <= 1.0f && f.score >= 0.0f && f.score <= 1.0f && f.error >= 0.0f);
        EXPECT(f.center[0] > 0.0f && f.center[0] < 1.0f && f.center[1] > 0.0f && f.center[1] < 1.0f);
    }
    printf("first frame (%.3f, %.3f, %.3f) m yaw %.3f pitch %.3f rad at %.3f s\n", poses[0].x, poses[0].y, poses[0].z, poses[0].yaw, poses[0].pitch, times[0]);
    EXPECT_ERROR(gait_follow_poses(shot, poses, info.frame_count - 1), GAIT_STATUS_BUFFER_TOO_SMALL, "frames");
    GaitFollowFrame past;
    memset(&past, 0, sizeof past);
    past.struct_size = sizeof past;
    EXPECT_ERROR(gait_follow_frame(shot, info.frame_count, &past), GAIT_STATUS_INVALID_ARGUMENT, "out of range");
    free(poses);
    free(times);

    /* The same orbit by name: the same shot. */
    GaitFollowRequest by_name = follow_request(GAIT_SHOT_MODE_FOLLOW);
    by_name.mode_name = "orbit";
    GaitFollow *again = NULL;
    CHECK(gait_follow(scene, &by_name, &again));
    GaitFollowFrame a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    a.struct_size = b.struct_size = sizeof a;
    CHECK(gait_follow_frame(shot, info.frame_count / 2, &a));
    CHECK(gait_follow_frame(again, info.frame_count / 2, &b));
    EXPECT(memcmp(&a, &b, sizeof a) == 0);
    CHECK(gait_follow_free(again));

    /* Its exports: the JSON, USD, glTF and contact sheet, with small frames. */
    GaitFollowExportOptions options;
    memset(&options, 0, sizeof options);
    options.struct_size = sizeof options;
    options.frame_width = no_frames ? 0 : 96;
    options.no_frames = (uint32_t)no_frames;
    options.force = 1;
    GaitFollowExportInfo written;
    memset(&written, 0, sizeof written);
    written.struct_size = sizeof written;
    CHECK(gait_follow_export(shot, argv[1], &options, &written));
    printf("exported %u files, %u frames, mp4 %u (no ffmpeg %u)\n", written.written_count, written.frame_count, written.has_mp4, written.no_ffmpeg);
    if (no_frames) {
        EXPECT(written.frame_count == 0 && written.written_count == 4 && !written.has_mp4 && !written.no_ffmpeg);
    } else {
        EXPECT(written.frame_count == info.frame_count && written.written_count >= 5);
        EXPECT(written.has_mp4 != written.no_ffmpeg);
    }

    /* Refusals, by name, leaving *out NULL. */
    GaitFollowRequest bad_mode = follow_request(GAIT_SHOT_MODE_FOLLOW);
    bad_mode.mode_name = "zoom";
    GaitFollow *none = (GaitFollow *)&bad_mode; /* not NULL: a failed call sets it to NULL */
    EXPECT_ERROR(gait_follow(scene, &bad_mode, &none), GAIT_STATUS_INVALID_ARGUMENT, "unknown mode \"zoom\"");
    EXPECT(none == NULL);
    printf("bad mode: %s\n", gait_last_error());
    bad_mode = follow_request((GaitShotMode)42);
    EXPECT_ERROR(gait_follow(scene, &bad_mode, &none), GAIT_STATUS_INVALID_ARGUMENT, "request->mode is 42");
    GaitFollowRequest nobody = follow_request(GAIT_SHOT_MODE_ORBIT);
    nobody.subject = "nobody";
    EXPECT_ERROR(gait_follow(scene, &nobody, &none), GAIT_STATUS_INVALID_ARGUMENT, "\"nobody\" is not a subject of the scene (subjects: \"figure\")");
    printf("unknown subject: %s\n", gait_last_error());
    GaitFollowRequest slow = follow_request(GAIT_SHOT_MODE_ORBIT);
    slow.fps = -24.0f;
    EXPECT_ERROR(gait_follow(scene, &slow, &none), GAIT_STATUS_INVALID_ARGUMENT, "fps");
    GaitFollowRequest old = follow_request(GAIT_SHOT_MODE_ORBIT);
    old.struct_size = 8;
    EXPECT_ERROR(gait_follow(scene, &old, &none), GAIT_STATUS_STRUCT_SIZE, "sizeof(GaitFollowRequest)");
    EXPECT(none == NULL);

    /* A scene without moving subjects says how to add one. */
    GaitScene *bare = NULL;
    CHECK(gait_scene_load(rt, "builtin:room", &bare));
    GaitFollowRequest plain = follow_request(GAIT_SHOT_MODE_FOLLOW);
    EXPECT_ERROR(gait_follow(bare, &plain, &none), GAIT_STATUS_INVALID_ARGUMENT, "no moving subjects");
    CHECK(gait_scene_free(bare));

    /* A shot in a learned style: refusals by name, before any model is looked for. */
    GaitImitateRequest bad_style = imitate_request(GAIT_STYLE_FOLLOW);
    bad_style.style = 6;
    GaitFollow *learned = (GaitFollow *)&bad_style; /* not NULL: a failed call sets it to NULL */
    EXPECT_ERROR(gait_imitate(scene, &bad_style, NULL, &learned), GAIT_STATUS_INVALID_ARGUMENT, "request->style is 6");
    EXPECT(learned == NULL);
    printf("bad style: %s\n", gait_last_error());
    GaitImitateRequest bad_assist = imitate_request(GAIT_STYLE_ORBIT);
    bad_assist.framing_assist = 1.5f;
    EXPECT_ERROR(gait_imitate(scene, &bad_assist, NULL, &learned), GAIT_STATUS_INVALID_ARGUMENT, "framing_assist: 1.5 must be in [0, 1]");
    GaitImitateRequest bad_path = imitate_request(GAIT_STYLE_ORBIT);
    bad_path.path_assist = 2.0f; /* ABI 9; 0 is the default, negative none */
    EXPECT_ERROR(gait_imitate(scene, &bad_path, NULL, &learned), GAIT_STATUS_INVALID_ARGUMENT, "path_assist: 2 must be in [0, 1]");
    GaitImitateRequest old_imitate = imitate_request(GAIT_STYLE_ORBIT);
    old_imitate.struct_size = 8;
    EXPECT_ERROR(gait_imitate(scene, &old_imitate, NULL, &learned), GAIT_STATUS_STRUCT_SIZE, "sizeof(GaitImitateRequest)");
    EXPECT_ERROR(gait_imitate(scene, NULL, NULL, &learned), GAIT_STATUS_NULL_POINTER, "`request` is NULL");
    EXPECT_ERROR(gait_imitate(scene, &bad_style, (GaitStyleModel *)scene, &learned), GAIT_STATUS_INVALID_HANDLE, "not a style model");
    GaitStyleModel *no_model = (GaitStyleModel *)&bad_style;
    EXPECT_ERROR(gait_style_model_load("no/such/style_model_folder", &no_model), GAIT_STATUS_INVALID_ARGUMENT, "no/such/style_model_folder/style_model.json");
    EXPECT(no_model == NULL);
    printf("missing model: %s\n", gait_last_error());
    GaitImitationInfo not_learned;
    memset(&not_learned, 0, sizeof not_learned);
    not_learned.struct_size = sizeof not_learned;
    EXPECT_ERROR(gait_follow_imitation_info(shot, &not_learned), GAIT_STATUS_INVALID_ARGUMENT, "not an imitation");
    /* NULL: the built-in model, or the reason this build has none. */
    GaitImitateRequest builtin = imitate_request(GAIT_STYLE_FOLLOW);
    builtin.duration_s = 2.0f;
    GaitStatus builtin_status = gait_imitate(scene, &builtin, NULL, &learned);
    if (builtin_status == GAIT_STATUS_OK) {
        GaitFollowInfo builtin_info;
        memset(&builtin_info, 0, sizeof builtin_info);
        builtin_info.struct_size = sizeof builtin_info;
        CHECK(gait_follow_info(learned, &builtin_info));
        EXPECT(builtin_info.frame_count == 2 * 24 + 1);
        printf("built-in style model: a learned follow shot\n");
        CHECK(gait_follow_free(learned));
    } else {
        EXPECT_ERROR(builtin_status, GAIT_STATUS_INVALID_ARGUMENT, "no built-in style model");
        EXPECT(learned == NULL);
        printf("no built-in model: %s\n", gait_last_error());
    }
    if (style_model != NULL) {
        char dir[4096];
        EXPECT(snprintf(dir, sizeof dir, "%s/imitation", argv[1]) < (int)sizeof dir);
        learned_shots(scene, style_model, dir);
    } else {
        printf("learned-style shots skipped: no --style-model\n");
    }

    /* The shot outlives its scene; the runtime frees whatever is left. */
    CHECK(gait_scene_free(scene));
    CHECK(gait_follow_info(shot, &info));
    CHECK(gait_follow_free(shot));
    EXPECT_ERROR(gait_follow_free(shot), GAIT_STATUS_INVALID_HANDLE, "not valid");
    CHECK(gait_runtime_destroy(rt));
    printf("follow checks passed\n");
    return 0;
}

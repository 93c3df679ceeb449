/* A camera rig through the C ABI, as a C host would use it: the UR3e arm with the
 * RealSense D415 on its flange stands in builtin:room; a small CMA-ES tour and a shot on
 * it, the tour's joints read back and checked; a rig that cannot be read and an older
 * caller's request without the rig field. Compiled and run by tests/c_host.rs.
 *
 *   ./rig_tour URDF ATTACH MISSING_URDF   (paths as given: relative to the working folder)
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

static GaitTourRequest small_tour(void) {
    GaitTourRequest req;
    memset(&req, 0, sizeof req);
    req.struct_size = sizeof req;
    req.seed = 3;
    req.popsize = 8;
    req.generations = 2;
    req.start_candidates = 8;
    req.no_policy = 1; /* CMA-ES: the small budget above */
    return req;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s URDF ATTACH MISSING_URDF\n", argv[0]);
        return 2;
    }
    EXPECT(gait_abi_version() == GAIT_ABI_VERSION && GAIT_ABI_VERSION >= 6);
    GaitRuntimeConfig config;
    memset(&config, 0, sizeof config);
    config.struct_size = sizeof config;
    config.abi_version = GAIT_ABI_VERSION;
    config.aesthetic_size = 64;
    GaitRuntime *rt = NULL;
    CHECK(gait_runtime_create(&config, &rt));
    GaitScene *scene = NULL;
    CHECK(gait_scene_load(rt, "builtin:room", &scene));

    /* The arm on a 0.8 m pedestal, free of the furniture; the camera on its flange. */
    const char *attach[1] = {argv[2]};
    GaitRigDesc rig;
    memset(&rig, 0, sizeof rig);
    rig.struct_size = sizeof rig;
    rig.urdf = argv[1];
    rig.attach_count = 1;
    rig.attach = attach;
    rig.base_position[0] = 2.6f;
    rig.base_position[1] = 0.8f;
    rig.base_position[2] = 2.5f;
    rig.base_yaw = 0.0f;
    rig.camera_link = NULL; /* the D415's color optical frame */

    GaitTourRequest req = small_tour();
    req.rig = &rig;
    GaitTour *tour = NULL;
    CHECK(gait_suggest_tour(rt, scene, &req, &tour));
    GaitTourInfo info;
    memset(&info, 0, sizeof info);
    info.struct_size = sizeof info;
    CHECK(gait_tour_info(tour, &info));
    GaitTourRigInfo rinfo;
    memset(&rinfo, 0, sizeof rinfo);
    rinfo.struct_size = sizeof rinfo;
    CHECK(gait_tour_rig_info(tour, &rinfo));
    printf("rig tour: %u keyframes, %u frames over %.2f s (asked %.2f s, retimed %u), %u joints, %u blocked frames, max roll %.2f deg\n",
           info.keyframe_count, info.frame_count, rinfo.duration_s, rinfo.requested_duration_s, rinfo.retimed, rinfo.joint_count,
           rinfo.blocked_frame_count, rinfo.max_roll * 57.29578f);
    EXPECT(rinfo.struct_size == sizeof rinfo);
    EXPECT(rinfo.has_rig == 1);
    EXPECT(rinfo.joint_count == 6);
    EXPECT(rinfo.frame_count == info.frame_count);
    EXPECT(info.keyframe_count == 16 && info.frame_count > info.keyframe_count);
    EXPECT(rinfo.duration_s == info.duration_s && rinfo.duration_s >= rinfo.requested_duration_s);
    EXPECT((rinfo.retimed != 0) == (rinfo.duration_s > rinfo.requested_duration_s));

    /* The joints: names, units, limits. */
    for (uint32_t j = 0; j < rinfo.joint_count; j++) {
        GaitRigJointInfo joint;
        memset(&joint, 0, sizeof joint);
        joint.struct_size = sizeof joint;
        CHECK(gait_tour_rig_joint_info(tour, j, &joint));
        char *name = malloc(joint.name_len + 1);
        EXPECT(name != NULL);
        CHECK(gait_tour_rig_joint_name(tour, j, name, joint.name_len + 1));
        EXPECT(strlen(name) == joint.name_len);
        printf("joint %u %s (%s): peak %.3f, limit %.3f /s\n", j, name, joint.unit == GAIT_JOINT_UNIT_METER ? "m" : "rad", joint.peak_velocity,
               joint.velocity_limit);
        EXPECT(joint.unit == GAIT_JOINT_UNIT_RADIAN);
        EXPECT(joint.peak_velocity >= 0.0f && joint.peak_velocity <= joint.velocity_limit * 1.0001f);
        if (j == 0) EXPECT(strcmp(name, "ur_shoulder_pan_joint") == 0);
        free(name);
    }
    char short_name[4];
    EXPECT_ERROR(gait_tour_rig_joint_name(tour, 0, short_name, sizeof short_name), GAIT_STATUS_BUFFER_TOO_SMALL, "needs 22");
    EXPECT_ERROR(gait_tour_rig_joint_name(tour, 0, NULL, 64), GAIT_STATUS_NULL_POINTER, "`name` is NULL");
    EXPECT_ERROR(gait_tour_rig_joint_name(tour, 6, short_name, sizeof short_name), GAIT_STATUS_INVALID_ARGUMENT, "joint 6 is out of range");

    /* Every frame's joints, finite. */
    float q[6];
    for (uint32_t f = 0; f < rinfo.frame_count; f++) {
        for (int j = 0; j < 6; j++) q[j] = NAN;
        CHECK(gait_tour_rig_joints(tour, f, q, 6));
        for (int j = 0; j < 6; j++) {
            if (!isfinite(q[j])) {
                fprintf(stderr, "frame %u joint %d is %f\n", f, j, q[j]);
                return 1;
            }
        }
    }
    CHECK(gait_tour_rig_joints(tour, rinfo.frame_count - 1, q, 6));
    printf("last frame joints: %.3f %.3f %.3f %.3f %.3f %.3f\n", q[0], q[1], q[2], q[3], q[4], q[5]);
    EXPECT_ERROR(gait_tour_rig_joints(tour, rinfo.frame_count, q, 6), GAIT_STATUS_INVALID_ARGUMENT, "out of range");
    EXPECT_ERROR(gait_tour_rig_joints(tour, 0, q, 5), GAIT_STATUS_BUFFER_TOO_SMALL, "6 joints");
    EXPECT_ERROR(gait_tour_rig_joints(tour, 0, NULL, 6), GAIT_STATUS_NULL_POINTER, "`values` is NULL");
    CHECK(gait_tour_free(tour));

    /* A shot the arm reaches. */
    GaitShotsRequest sreq;
    memset(&sreq, 0, sizeof sreq);
    sreq.struct_size = sizeof sreq;
    sreq.k = 1;
    sreq.seed = 3;
    sreq.samples = 16;
    sreq.rig = &rig;
    GaitShots *shots = NULL;
    CHECK(gait_suggest_shots(rt, scene, &sreq, &shots));
    uint32_t count = 0;
    CHECK(gait_shots_count(shots, &count));
    EXPECT(count == 1);
    GaitShot shot;
    memset(&shot, 0, sizeof shot);
    shot.struct_size = sizeof shot;
    CHECK(gait_shot(shots, 0, &shot));
    printf("rig shot: score %.3f at (%.3f, %.3f, %.3f) m\n", shot.score, shot.pose.x, shot.pose.y, shot.pose.z);
    CHECK(gait_shots_free(shots));

    /* A rig whose file does not exist: refused by name, before any planning. */
    GaitRigDesc missing = rig;
    missing.urdf = argv[3];
    req.rig = &missing;
    tour = (GaitTour *)&missing; /* not NULL: a failed call sets it to NULL */
    EXPECT_ERROR(gait_suggest_tour(rt, scene, &req, &tour), GAIT_STATUS_INVALID_ARGUMENT, argv[3]);
    EXPECT(tour == NULL);
    printf("missing rig: %s\n", gait_last_error());
    sreq.rig = &missing;
    EXPECT_ERROR(gait_suggest_shots(rt, scene, &sreq, &shots), GAIT_STATUS_INVALID_ARGUMENT, argv[3]);
    GaitRigDesc no_file = rig;
    no_file.urdf = NULL;
    req.rig = &no_file;
    EXPECT_ERROR(gait_suggest_tour(rt, scene, &req, &tour), GAIT_STATUS_NULL_POINTER, "request->rig->urdf");
    GaitRigDesc no_attach = rig;
    no_attach.attach = NULL;
    req.rig = &no_attach;
    EXPECT_ERROR(gait_suggest_tour(rt, scene, &req, &tour), GAIT_STATUS_NULL_POINTER, "request->rig->attach");
    GaitRigDesc far = rig;
    far.base_position[0] = 1e6f;
    req.rig = &far;
    EXPECT_ERROR(gait_suggest_tour(rt, scene, &req, &tour), GAIT_STATUS_INVALID_ARGUMENT, "rig_base");

    /* A caller compiled before the rig field (ABI 5): a free camera, whatever follows. */
    GaitTourRequest old = small_tour();
    old.struct_size = offsetof(GaitTourRequest, rig);
    old.rig = &missing; /* past its struct_size: never read */
    CHECK(gait_suggest_tour(rt, scene, &old, &tour));
    memset(&rinfo, 0xFF, sizeof rinfo);
    rinfo.struct_size = sizeof rinfo;
    CHECK(gait_tour_rig_info(tour, &rinfo));
    EXPECT(rinfo.has_rig == 0 && rinfo.joint_count == 0 && rinfo.frame_count == 0);
    EXPECT_ERROR(gait_tour_rig_joints(tour, 0, q, 6), GAIT_STATUS_INVALID_ARGUMENT, "no rig");
    CHECK(gait_tour_free(tour));

    CHECK(gait_scene_free(scene));
    CHECK(gait_runtime_destroy(rt));
    printf("rig checks passed\n");
    return 0;
}

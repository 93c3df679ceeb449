/* GaitDirector: a Godot 3 GDNative (NativeScript 1.0) class that plans camera tours with
 * the GAIT runtime through its C ABI (gait.h) and nothing else.
 *
 * Godot's world is the runtime's: right-handed, +Y up, meters, a camera looking along
 * its −Z. A runtime pose (x, y, z, yaw, pitch; radians at the C ABI) becomes a Godot
 * Transform in one place, pose_to_godot(): the basis is a rotation by yaw about +Y, then
 * by pitch about the camera's own +X. Godot's front faces are clockwise, the runtime's
 * counter-clockwise: add_mesh flips each triangle.
 *
 * Threads: every method runs on the caller's thread (Godot's main thread in a game)
 * except start_tour's planning, which runs on a thread of its own that calls only gait_*
 * functions (never the Godot API) and hands its result back under a mutex;
 * tour_progress() polls it and finish_tour() collects it. gait_last_error() is per
 * thread, so the planning thread copies its message before it ends. */

#define _GNU_SOURCE
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include <gdnative_api_struct.gen.h>

#include "gait.h"

_Static_assert(sizeof(godot_vector3) == 3 * sizeof(float), "Godot built with 32-bit real_t");
_Static_assert(sizeof(godot_int) == sizeof(int32_t), "PoolIntArray elements are 32-bit");

static const godot_gdnative_core_api_struct *api;
static const godot_gdnative_ext_nativescript_api_struct *nativescript;

#define ERROR_LEN 2048

/* A tour being planned on the planning thread. */
enum JobState { JOB_IDLE = 0, JOB_PLANNING, JOB_DONE, JOB_FAILED };

typedef struct Job {
    pthread_t thread;
    int has_thread;
    enum JobState state;     /* under Director.lock */
    GaitRuntime *runtime;    /* borrowed: the director's, alive until the job is joined */
    GaitScene *scene;
    GaitTourRequest request;
    GaitTour *tour;          /* the result, under Director.lock */
    char error[ERROR_LEN];   /* under Director.lock */
    double started_s;
    double finished_s;
} Job;

typedef struct Director {
    GaitRuntime *runtime;
    GaitScene *scene;
    GaitSceneBuilder *builder;   /* meshes pushed by add_mesh, until build_scene */
    uint32_t pushed_meshes;
    GaitTour *tour;              /* the current tour */
    GaitPose *dense;             /* the current tour's dense path, frame by frame */
    uint32_t dense_count;
    float duration_s;
    pthread_mutex_t lock;
    Job job;
    char error[ERROR_LEN];
} Director;

/* ---------------------------------------------------------------- small helpers */

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static void set_error(Director *d, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(d->error, sizeof d->error, fmt, ap);
    va_end(ap);
}

/* Records a failed gait_* call: "<method>: <the library's message>". */
static void set_gait_error(Director *d, const char *method, GaitStatus status) {
    const char *message = gait_last_error();
    set_error(d, "%s: %s (GaitStatus %d)", method, message && *message ? message : "unknown error", (int)status);
}

static godot_variant variant_nil(void) {
    godot_variant v;
    api->godot_variant_new_nil(&v);
    return v;
}

static godot_variant variant_bool(int b) {
    godot_variant v;
    api->godot_variant_new_bool(&v, b ? 1 : 0);
    return v;
}

static godot_variant variant_real(double r) {
    godot_variant v;
    api->godot_variant_new_real(&v, r);
    return v;
}

static godot_variant variant_int(int64_t i) {
    godot_variant v;
    api->godot_variant_new_int(&v, i);
    return v;
}

static godot_variant variant_cstring(const char *s) {
    godot_string gs = api->godot_string_chars_to_utf8(s);
    godot_variant v;
    api->godot_variant_new_string(&v, &gs);
    api->godot_string_destroy(&gs);
    return v;
}

static godot_variant variant_vector3(float x, float y, float z) {
    godot_vector3 g;
    api->godot_vector3_new(&g, x, y, z);
    godot_variant v;
    api->godot_variant_new_vector3(&v, &g);
    return v;
}

/* A malloc'd UTF-8 copy of a Godot string (NULL when out of memory). */
static char *string_to_utf8(const godot_string *s) {
    godot_char_string cs = api->godot_string_utf8(s);
    const char *data = api->godot_char_string_get_data(&cs);
    char *copy = strdup(data ? data : "");
    api->godot_char_string_destroy(&cs);
    return copy;
}

static char *variant_to_utf8(const godot_variant *v) {
    godot_string s = api->godot_variant_as_string(v);
    char *out = string_to_utf8(&s);
    api->godot_string_destroy(&s);
    return out;
}

/* dict[key] = value; consumes `value`. */
static void dict_set(godot_dictionary *dict, const char *key, godot_variant value) {
    godot_variant k = variant_cstring(key);
    api->godot_dictionary_set(dict, &k, &value);
    api->godot_variant_destroy(&k);
    api->godot_variant_destroy(&value);
}

/* array.append(value); consumes `value`. */
static void array_push(godot_array *array, godot_variant value) {
    api->godot_array_append(array, &value);
    api->godot_variant_destroy(&value);
}

static godot_variant variant_from_array(godot_array *array) {
    godot_variant v;
    api->godot_variant_new_array(&v, array);
    api->godot_array_destroy(array);
    return v;
}

static godot_variant variant_from_dict(godot_dictionary *dict) {
    godot_variant v;
    api->godot_variant_new_dictionary(&v, dict);
    api->godot_dictionary_destroy(dict);
    return v;
}

static int is_number(const godot_variant *v) {
    godot_variant_type t = api->godot_variant_get_type(v);
    return t == GODOT_VARIANT_TYPE_INT || t == GODOT_VARIANT_TYPE_REAL;
}

static const char *type_name(godot_variant_type t) {
    switch (t) {
    case GODOT_VARIANT_TYPE_NIL: return "null";
    case GODOT_VARIANT_TYPE_BOOL: return "bool";
    case GODOT_VARIANT_TYPE_INT: return "int";
    case GODOT_VARIANT_TYPE_REAL: return "float";
    case GODOT_VARIANT_TYPE_STRING: return "String";
    case GODOT_VARIANT_TYPE_TRANSFORM: return "Transform";
    case GODOT_VARIANT_TYPE_COLOR: return "Color";
    case GODOT_VARIANT_TYPE_NODE_PATH: return "NodePath";
    case GODOT_VARIANT_TYPE_DICTIONARY: return "Dictionary";
    case GODOT_VARIANT_TYPE_ARRAY: return "Array";
    case GODOT_VARIANT_TYPE_POOL_INT_ARRAY: return "PoolIntArray";
    case GODOT_VARIANT_TYPE_POOL_VECTOR3_ARRAY: return "PoolVector3Array";
    default: return "another type";
    }
}

/* Checks a method's argument count and types (Godot 3 does not check NativeScript
 * arguments); on a mismatch records an error naming the argument and returns 0. A
 * REAL slot also takes an INT, a STRING slot named "path" also takes a NodePath. */
static int check_args(Director *d, const char *method, int num_args, godot_variant **args, int want,
                      const godot_variant_type *types, const char *const *names) {
    if (num_args != want) {
        set_error(d, "%s: takes %d argument%s, got %d", method, want, want == 1 ? "" : "s", num_args);
        return 0;
    }
    for (int i = 0; i < want; i++) {
        godot_variant_type t = api->godot_variant_get_type(args[i]);
        int ok = t == types[i] || (types[i] == GODOT_VARIANT_TYPE_REAL && t == GODOT_VARIANT_TYPE_INT) ||
                 (types[i] == GODOT_VARIANT_TYPE_NODE_PATH && t == GODOT_VARIANT_TYPE_STRING);
        if (!ok) {
            set_error(d, "%s: argument %d (%s) must be a %s, got a %s", method, i + 1, names[i], type_name(types[i]),
                      type_name(t));
            return 0;
        }
    }
    return 1;
}

/* ---------------------------------------------------------------- poses <-> Transform */

/* The one conversion from a runtime pose (meters, radians) to Godot: the orientation
 * q = rotation(+Y, yaw) · rotation(+X, pitch) as a quaternion, the Transform's basis
 * built from it and its origin the position. Either output may be NULL. */
static void pose_to_godot(const GaitPose *pose, godot_transform *transform, godot_quat *rotation) {
    float sy = sinf(pose->yaw * 0.5f), cy = cosf(pose->yaw * 0.5f);
    float sp = sinf(pose->pitch * 0.5f), cp = cosf(pose->pitch * 0.5f);
    godot_quat q;
    api->godot_quat_new(&q, cy * sp, sy * cp, -sy * sp, cy * cp);
    if (rotation) *rotation = q;
    if (transform) {
        godot_basis basis;
        api->godot_basis_new_with_euler_quat(&basis, &q);
        godot_vector3 origin;
        api->godot_vector3_new(&origin, pose->x, pose->y, pose->z);
        api->godot_transform_new(transform, &basis, &origin);
    }
}

static godot_variant variant_pose_transform(const GaitPose *pose) {
    godot_transform t;
    pose_to_godot(pose, &t, NULL);
    godot_variant v;
    api->godot_variant_new_transform(&v, &t);
    return v;
}

static float vec_axis(const godot_vector3 *v, godot_vector3_axis axis) { return api->godot_vector3_get_axis(v, axis); }

/* A camera Transform back to a pose: the view direction is the basis' −Z; roll is
 * dropped (the runtime's cameras are level). */
static GaitPose godot_to_pose(const godot_transform *t) {
    godot_basis basis = api->godot_transform_get_basis(t);
    godot_vector3 z = api->godot_basis_get_axis(&basis, 2);
    godot_vector3 o = api->godot_transform_get_origin(t);
    float fx = -vec_axis(&z, GODOT_VECTOR3_AXIS_X), fy = -vec_axis(&z, GODOT_VECTOR3_AXIS_Y),
          fz = -vec_axis(&z, GODOT_VECTOR3_AXIS_Z);
    float len = sqrtf(fx * fx + fy * fy + fz * fz);
    GaitPose p = {vec_axis(&o, GODOT_VECTOR3_AXIS_X), vec_axis(&o, GODOT_VECTOR3_AXIS_Y), vec_axis(&o, GODOT_VECTOR3_AXIS_Z), 0, 0};
    if (len > 0) {
        fx /= len; fy /= len; fz /= len;
        p.yaw = atan2f(-fx, -fz);
        p.pitch = asinf(fy < -1 ? -1 : fy > 1 ? 1 : fy);
    }
    return p;
}

/* ---------------------------------------------------------------- the current tour */

static void drop_tour(Director *d) {
    if (d->tour) gait_tour_free(d->tour);
    d->tour = NULL;
    free(d->dense);
    d->dense = NULL;
    d->dense_count = 0;
    d->duration_s = 0;
}

/* Makes `tour` the current one and reads its dense path: frame i at i × duration /
 * (frames − 1) seconds, where gait_tour_sample returns that frame exactly. */
static int adopt_tour(Director *d, GaitTour *tour, const char *method) {
    GaitTourInfo info = {sizeof info};
    GaitStatus s = gait_tour_info(tour, &info);
    if (s != GAIT_STATUS_OK) {
        set_gait_error(d, method, s);
        gait_tour_free(tour);
        return 0;
    }
    GaitPose *dense = calloc(info.frame_count ? info.frame_count : 1, sizeof *dense);
    if (!dense) {
        set_error(d, "%s: out of memory for %u dense frames", method, info.frame_count);
        gait_tour_free(tour);
        return 0;
    }
    for (uint32_t i = 0; i < info.frame_count; i++) {
        float t = info.frame_count > 1 ? info.duration_s * (float)i / (float)(info.frame_count - 1) : 0.0f;
        s = gait_tour_sample(tour, t, &dense[i]);
        if (s != GAIT_STATUS_OK) {
            set_gait_error(d, method, s);
            free(dense);
            gait_tour_free(tour);
            return 0;
        }
    }
    drop_tour(d);
    d->tour = tour;
    d->dense = dense;
    d->dense_count = info.frame_count;
    d->duration_s = info.duration_s;
    return 1;
}

/* The current tour's keyframes as an Array of {transform, time, score, reward, valid,
 * pose}; `score` is the aesthetic score A in [0, 1], `pose` the C ABI's
 * [x, y, z, yaw, pitch] (meters, radians). */
static godot_variant keyframes_variant(Director *d, const char *method) {
    godot_array out;
    api->godot_array_new(&out);
    uint32_t count = 0;
    GaitStatus s = gait_tour_keyframe_count(d->tour, &count);
    if (s != GAIT_STATUS_OK) set_gait_error(d, method, s);
    for (uint32_t i = 0; s == GAIT_STATUS_OK && i < count; i++) {
        GaitKeyframe k = {sizeof k};
        s = gait_tour_keyframe(d->tour, i, &k);
        if (s != GAIT_STATUS_OK) {
            set_gait_error(d, method, s);
            break;
        }
        godot_dictionary kd;
        api->godot_dictionary_new(&kd);
        dict_set(&kd, "transform", variant_pose_transform(&k.pose));
        dict_set(&kd, "time", variant_real(k.time_s));
        dict_set(&kd, "score", variant_real(k.aesthetic));
        dict_set(&kd, "reward", variant_real(k.reward));
        dict_set(&kd, "valid", variant_bool(k.valid));
        godot_array pose;
        api->godot_array_new(&pose);
        const float parts[5] = {k.pose.x, k.pose.y, k.pose.z, k.pose.yaw, k.pose.pitch};
        for (int j = 0; j < 5; j++) array_push(&pose, variant_real(parts[j]));
        dict_set(&kd, "pose", variant_from_array(&pose));
        array_push(&out, variant_from_dict(&kd));
    }
    return variant_from_array(&out);
}

/* ---------------------------------------------------------------- options -> request */

/* Reads a tour request from a Dictionary mirroring GaitTourRequest: seed (int), planner
 * ("default", "greedy", "sequence"), budget (seconds of wall clock), start (a camera
 * Transform), popsize, generations, sigma, start_candidates, frames_between, duration
 * (seconds), smooth, remember, no_policy. Keys left out take the runtime's defaults
 * (zero in the request); an unknown key or a wrong type is an error naming it. */
static int read_tour_options(Director *d, const char *method, const godot_dictionary *options, GaitTourRequest *r) {
    memset(r, 0, sizeof *r);
    r->struct_size = sizeof *r;
    godot_array keys = api->godot_dictionary_keys(options);
    int ok = 1;
    for (godot_int i = 0; ok && i < api->godot_array_size(&keys); i++) {
        godot_variant key = api->godot_array_get(&keys, i);
        godot_variant value = api->godot_dictionary_get(options, &key);
        char *name = variant_to_utf8(&key);
        godot_variant_type t = api->godot_variant_get_type(&value);
        const char *want = NULL;
        if (!name) {
            set_error(d, "%s: out of memory", method);
            ok = 0;
        } else if (!strcmp(name, "seed")) {
            if (t != GODOT_VARIANT_TYPE_INT) want = "an int";
            else r->seed = (uint64_t)api->godot_variant_as_int(&value);
        } else if (!strcmp(name, "planner")) {
            char *p = t == GODOT_VARIANT_TYPE_STRING ? variant_to_utf8(&value) : NULL;
            if (!p) want = "a String (\"default\", \"greedy\" or \"sequence\")";
            else if (!strcmp(p, "default")) r->planner_mode = GAIT_PLANNER_MODE_DEFAULT;
            else if (!strcmp(p, "greedy")) r->planner_mode = GAIT_PLANNER_MODE_GREEDY;
            else if (!strcmp(p, "sequence")) r->planner_mode = GAIT_PLANNER_MODE_SEQUENCE;
            else {
                set_error(d, "%s: option planner is \"%s\" (allowed: \"default\", \"greedy\", \"sequence\")", method, p);
                ok = 0;
            }
            free(p);
        } else if (!strcmp(name, "budget")) {
            if (!is_number(&value)) want = "a number of seconds";
            else r->time_budget_s = (float)api->godot_variant_as_real(&value);
        } else if (!strcmp(name, "start")) {
            if (t != GODOT_VARIANT_TYPE_TRANSFORM) want = "a Transform";
            else {
                godot_transform start = api->godot_variant_as_transform(&value);
                r->has_start = 1;
                r->start = godot_to_pose(&start);
            }
        } else if (!strcmp(name, "popsize") || !strcmp(name, "generations") || !strcmp(name, "start_candidates") ||
                   !strcmp(name, "frames_between")) {
            if (t != GODOT_VARIANT_TYPE_INT) want = "an int";
            else {
                int64_t n = api->godot_variant_as_int(&value);
                if (n < 0 || n > UINT32_MAX) {
                    set_error(d, "%s: option %s is %lld (allowed: 0 for the default, or a positive int)", method, name,
                              (long long)n);
                    ok = 0;
                }
                uint32_t u = (uint32_t)n;
                if (!strcmp(name, "popsize")) r->popsize = u;
                else if (!strcmp(name, "generations")) r->generations = u;
                else if (!strcmp(name, "start_candidates")) r->start_candidates = u;
                else r->frames_between = u;
            }
        } else if (!strcmp(name, "sigma") || !strcmp(name, "duration")) {
            if (!is_number(&value)) want = "a number";
            else if (!strcmp(name, "sigma")) r->sigma = (float)api->godot_variant_as_real(&value);
            else r->duration_s = (float)api->godot_variant_as_real(&value);
        } else if (!strcmp(name, "smooth") || !strcmp(name, "remember") || !strcmp(name, "no_policy")) {
            if (t != GODOT_VARIANT_TYPE_BOOL) want = "a bool";
            else {
                uint32_t b = api->godot_variant_as_bool(&value) ? 1 : 0;
                if (!strcmp(name, "smooth")) r->smooth = b;
                else if (!strcmp(name, "remember")) r->remember = b;
                else r->no_policy = b;
            }
        } else {
            set_error(d, "%s: unknown option \"%s\" (known: seed, planner, budget, start, popsize, generations, sigma, "
                         "start_candidates, frames_between, duration, smooth, remember, no_policy)",
                      method, name);
            ok = 0;
        }
        if (want) {
            set_error(d, "%s: option %s must be %s, got a %s", method, name, want, type_name(t));
            ok = 0;
        }
        free(name);
        api->godot_variant_destroy(&value);
        api->godot_variant_destroy(&key);
    }
    api->godot_array_destroy(&keys);
    return ok;
}

/* ---------------------------------------------------------------- the planning thread */

static void *plan_thread(void *arg) {
    Director *d = arg;
#ifdef __linux__
    /* Below the game's priority, so on a small CPU the frames win over planning. */
    setpriority(PRIO_PROCESS, (id_t)syscall(SYS_gettid), 10);
#endif
    GaitTour *tour = NULL;
    GaitStatus s = gait_suggest_tour(d->job.runtime, d->job.scene, &d->job.request, &tour);
    pthread_mutex_lock(&d->lock);
    if (s == GAIT_STATUS_OK) {
        d->job.tour = tour;
        d->job.state = JOB_DONE;
    } else {
        snprintf(d->job.error, sizeof d->job.error, "start_tour: %s (GaitStatus %d)", gait_last_error(), (int)s);
        d->job.state = JOB_FAILED;
    }
    d->job.finished_s = now_s();
    pthread_mutex_unlock(&d->lock);
    return NULL;
}

static enum JobState job_state(Director *d) {
    pthread_mutex_lock(&d->lock);
    enum JobState s = d->job.state;
    pthread_mutex_unlock(&d->lock);
    return s;
}

/* Refuses a call that would change the scene or plan while start_tour's thread plans. */
static int not_planning(Director *d, const char *method) {
    if (job_state(d) == JOB_PLANNING) {
        set_error(d, "%s: a tour is still planning (start_tour); wait for tour_progress().state == \"done\" and call "
                     "finish_tour() first",
                  method);
        return 0;
    }
    return 1;
}

/* Waits for the planning thread (it has finished or is finishing) and takes its tour. */
static GaitTour *join_job(Director *d, GaitStatus *failed) {
    if (!d->job.has_thread) return NULL;
    pthread_join(d->job.thread, NULL);
    d->job.has_thread = 0;
    GaitTour *tour = d->job.tour;
    *failed = d->job.state == JOB_FAILED ? GAIT_STATUS_PLAN : GAIT_STATUS_OK;
    if (*failed) snprintf(d->error, sizeof d->error, "%s", d->job.error);
    d->job.tour = NULL;
    d->job.state = JOB_IDLE;
    return tour;
}

/* ---------------------------------------------------------------- instance lifetime */

static void *director_new(godot_object *owner, void *method_data) {
    (void)owner;
    (void)method_data;
    Director *d = api->godot_alloc(sizeof *d);
    if (!d) return NULL;
    memset(d, 0, sizeof *d);
    pthread_mutex_init(&d->lock, NULL);
    GaitRuntimeConfig config = {sizeof config, GAIT_ABI_VERSION};
    GaitStatus s = gait_runtime_create(&config, &d->runtime);
    if (s != GAIT_STATUS_OK) set_gait_error(d, "GaitDirector.new", s);
    return d;
}

static void director_free(godot_object *owner, void *method_data, void *user_data) {
    (void)owner;
    (void)method_data;
    Director *d = user_data;
    if (!d) return;
    GaitStatus failed;
    GaitTour *pending = join_job(d, &failed); /* waits for a tour still planning */
    if (pending) gait_tour_free(pending);
    drop_tour(d);
    if (d->builder) gait_scene_builder_free(d->builder);
    if (d->scene) gait_scene_free(d->scene);
    if (d->runtime) gait_runtime_destroy(d->runtime);
    pthread_mutex_destroy(&d->lock);
    api->godot_free(d);
}

#define METHOD(name) \
    static godot_variant name(godot_object *owner, void *method_data, void *user_data, int num_args, godot_variant **args)
#define UNUSED_METHOD_ARGS \
    (void)owner;           \
    (void)method_data

static int have_runtime(Director *d, const char *method) {
    if (d->runtime) return 1;
    set_error(d, "%s: the runtime could not be created", method);
    return 0;
}

static int have_scene(Director *d, const char *method) {
    if (d->scene) return 1;
    set_error(d, "%s: no scene (call open_scene, or add_mesh and build_scene, first)", method);
    return 0;
}

static void replace_scene(Director *d, GaitScene *scene) {
    drop_tour(d);
    if (d->scene) gait_scene_free(d->scene);
    d->scene = scene;
}

/* ---------------------------------------------------------------- methods */

/* open_scene(path: String) -> bool: loads a glTF, USD, OBJ, STL, PLY or COLLADA file or
 * a built-in scene (builtin:room) through the runtime; a res:// or user:// path is
 * resolved by ProjectSettings.globalize_path. On failure the current scene stays and
 * last_error() names the file and the cause. */
METHOD(director_open_scene) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    static const godot_variant_type types[] = {GODOT_VARIANT_TYPE_STRING};
    static const char *const names[] = {"path"};
    if (!check_args(d, "open_scene", num_args, args, 1, types, names) || !have_runtime(d, "open_scene") ||
        !not_planning(d, "open_scene"))
        return variant_bool(0);
    godot_string path = api->godot_variant_as_string(args[0]);
    if (api->godot_string_begins_with_char_array(&path, "res://") ||
        api->godot_string_begins_with_char_array(&path, "user://")) {
        static godot_method_bind *globalize;
        if (!globalize) globalize = api->godot_method_bind_get_method("ProjectSettings", "globalize_path");
        godot_object *settings = api->godot_global_get_singleton("ProjectSettings");
        godot_variant_call_error call_error;
        const godot_variant *call_args[] = {args[0]};
        godot_variant global = api->godot_method_bind_call(globalize, settings, call_args, 1, &call_error);
        api->godot_string_destroy(&path);
        path = api->godot_variant_as_string(&global);
        api->godot_variant_destroy(&global);
    }
    char *utf8 = string_to_utf8(&path);
    api->godot_string_destroy(&path);
    if (!utf8) {
        set_error(d, "open_scene: out of memory");
        return variant_bool(0);
    }
    GaitScene *scene = NULL;
    GaitStatus s = gait_scene_load(d->runtime, utf8, &scene);
    if (s != GAIT_STATUS_OK) {
        const char *message = gait_last_error();
        /* The runtime's message names the file; say it here too, for messages that don't. */
        if (message && strstr(message, utf8)) set_error(d, "open_scene: %s", message);
        else set_error(d, "open_scene: %s: %s", utf8, message ? message : "cannot be loaded");
        free(utf8);
        return variant_bool(0);
    }
    free(utf8);
    replace_scene(d, scene);
    return variant_bool(1);
}

/* sRGB (Godot's Color) to the linear RGB the runtime takes. */
static float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f); }

/* add_mesh(vertices: PoolVector3Array, indices: PoolIntArray, transform: Transform,
 * name: String, color: Color) -> bool: one triangle mesh of the engine's in meters, +Y up,
 * Godot's clockwise front faces (flipped here to the runtime's counter-clockwise); empty
 * `indices` means the vertices are the triangle list. `transform` is local to world,
 * `name` the label the judge's roles read ("floor", "wall", "sofa"), `color` the sRGB
 * albedo. Meshes collect until build_scene(). */
METHOD(director_add_mesh) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    static const godot_variant_type types[] = {GODOT_VARIANT_TYPE_POOL_VECTOR3_ARRAY, GODOT_VARIANT_TYPE_POOL_INT_ARRAY,
                                               GODOT_VARIANT_TYPE_TRANSFORM, GODOT_VARIANT_TYPE_STRING,
                                               GODOT_VARIANT_TYPE_COLOR};
    static const char *const names[] = {"vertices", "indices", "transform", "name", "color"};
    if (!check_args(d, "add_mesh", num_args, args, 5, types, names) || !have_runtime(d, "add_mesh") ||
        !not_planning(d, "add_mesh"))
        return variant_bool(0);
    if (!d->builder) {
        GaitSceneDesc desc = {sizeof desc};
        desc.up_axis = GAIT_UP_AXIS_Y;
        desc.meters_per_unit = 1.0f;
        desc.name = "godot";
        GaitStatus s = gait_scene_begin(d->runtime, &desc, &d->builder);
        if (s != GAIT_STATUS_OK) {
            set_gait_error(d, "add_mesh", s);
            return variant_bool(0);
        }
        d->pushed_meshes = 0;
    }
    godot_pool_vector3_array vertices = api->godot_variant_as_pool_vector3_array(args[0]);
    godot_pool_int_array indices = api->godot_variant_as_pool_int_array(args[1]);
    godot_transform transform = api->godot_variant_as_transform(args[2]);
    char *label = variant_to_utf8(args[3]);
    godot_color color = api->godot_variant_as_color(args[4]);

    int ok = 0;
    godot_int vertex_count = api->godot_pool_vector3_array_size(&vertices);
    godot_int given = api->godot_pool_int_array_size(&indices);
    godot_int index_count = given ? given : vertex_count;
    uint32_t *tri = malloc(sizeof *tri * (size_t)(index_count ? index_count : 1));
    godot_pool_vector3_array_read_access *vread = api->godot_pool_vector3_array_read(&vertices);
    godot_pool_int_array_read_access *iread = api->godot_pool_int_array_read(&indices);
    const float *positions = (const float *)api->godot_pool_vector3_array_read_access_ptr(vread);
    const godot_int *src = api->godot_pool_int_array_read_access_ptr(iread);
    if (!tri || !label) {
        set_error(d, "add_mesh: out of memory");
    } else if (index_count % 3 != 0) {
        set_error(d, "add_mesh: mesh \"%s\": %d indices is not a whole number of triangles", label, (int)index_count);
    } else {
        ok = 1;
        for (godot_int i = 0; i < index_count; i++) {
            godot_int v = given ? src[i] : i;
            if (v < 0) {
                set_error(d, "add_mesh: mesh \"%s\": index %d is %d (indices must be >= 0)", label, (int)i, (int)v);
                ok = 0;
                break;
            }
            tri[i] = (uint32_t)v;
        }
        /* Godot's front faces are clockwise, the runtime's counter-clockwise. */
        for (godot_int i = 0; ok && i + 2 < index_count; i += 3) {
            uint32_t t = tri[i + 1];
            tri[i + 1] = tri[i + 2];
            tri[i + 2] = t;
        }
    }
    if (ok) {
        /* Column-major 4x4: the basis' columns (its x, y, z axes), then the origin. */
        godot_basis basis = api->godot_transform_get_basis(&transform);
        godot_vector3 origin = api->godot_transform_get_origin(&transform);
        float m[16] = {0};
        for (int c = 0; c < 3; c++) {
            godot_vector3 axis = api->godot_basis_get_axis(&basis, c);
            for (int r = 0; r < 3; r++) m[c * 4 + r] = vec_axis(&axis, (godot_vector3_axis)r);
        }
        for (int r = 0; r < 3; r++) m[12 + r] = vec_axis(&origin, (godot_vector3_axis)r);
        m[15] = 1.0f;
        GaitMeshDesc mesh = {sizeof mesh};
        mesh.vertex_count = (uint32_t)vertex_count;
        mesh.positions = positions;
        mesh.index_count = (uint32_t)index_count;
        mesh.indices = tri;
        mesh.transform = m;
        mesh.base_color[0] = srgb_to_linear(api->godot_color_get_r(&color));
        mesh.base_color[1] = srgb_to_linear(api->godot_color_get_g(&color));
        mesh.base_color[2] = srgb_to_linear(api->godot_color_get_b(&color));
        mesh.base_color[3] = api->godot_color_get_a(&color);
        mesh.label = label;
        GaitStatus s = gait_scene_add_mesh(d->builder, &mesh);
        if (s != GAIT_STATUS_OK) {
            const char *message = gait_last_error();
            set_error(d, "add_mesh: mesh \"%s\": %s (GaitStatus %d)", label, message, (int)s);
            ok = 0;
        } else {
            d->pushed_meshes++;
        }
    }
    api->godot_pool_int_array_read_access_destroy(iread);
    api->godot_pool_vector3_array_read_access_destroy(vread);
    free(tri);
    free(label);
    api->godot_pool_int_array_destroy(&indices);
    api->godot_pool_vector3_array_destroy(&vertices);
    return variant_bool(ok);
}

/* build_scene() -> bool: prepares the meshes pushed with add_mesh as the scene (its
 * kind, interior for a closed room, detected from the geometry). */
METHOD(director_build_scene) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    if (!check_args(d, "build_scene", num_args, args, 0, NULL, NULL) || !have_runtime(d, "build_scene") ||
        !not_planning(d, "build_scene"))
        return variant_bool(0);
    if (!d->builder) {
        set_error(d, "build_scene: no meshes were added (add_mesh)");
        return variant_bool(0);
    }
    GaitScene *scene = NULL;
    GaitStatus s = gait_scene_end(d->builder, &scene); /* consumes the builder either way */
    d->builder = NULL;
    if (s != GAIT_STATUS_OK) {
        set_gait_error(d, "build_scene", s);
        return variant_bool(0);
    }
    replace_scene(d, scene);
    return variant_bool(1);
}

static const char *kind_name(uint32_t kind) {
    switch (kind) {
    case GAIT_SCENE_KIND_INTERIOR: return "interior";
    case GAIT_SCENE_KIND_OBJECT: return "object";
    case GAIT_SCENE_KIND_OPEN: return "open";
    default: return "auto";
    }
}

/* scene_info() -> Dictionary: {meshes, triangles, kind, bounds_min, bounds_max,
 * domain_min, domain_max} (Vector3s in meters; the domain is the box the camera may
 * occupy), or {} without a scene. */
METHOD(director_scene_info) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    godot_dictionary out;
    api->godot_dictionary_new(&out);
    if (check_args(d, "scene_info", num_args, args, 0, NULL, NULL) && have_scene(d, "scene_info")) {
        GaitSceneInfo info = {sizeof info};
        GaitStatus s = gait_scene_info(d->scene, &info);
        if (s != GAIT_STATUS_OK) {
            set_gait_error(d, "scene_info", s);
        } else {
            dict_set(&out, "meshes", variant_int(info.mesh_count));
            dict_set(&out, "triangles", variant_int((int64_t)info.triangle_count));
            dict_set(&out, "kind", variant_cstring(kind_name(info.scene_kind)));
            dict_set(&out, "bounds_min", variant_vector3(info.bounds_min[0], info.bounds_min[1], info.bounds_min[2]));
            dict_set(&out, "bounds_max", variant_vector3(info.bounds_max[0], info.bounds_max[1], info.bounds_max[2]));
            dict_set(&out, "domain_min", variant_vector3(info.domain_min[0], info.domain_min[1], info.domain_min[2]));
            dict_set(&out, "domain_max", variant_vector3(info.domain_max[0], info.domain_max[1], info.domain_max[2]));
        }
    }
    return variant_from_dict(&out);
}

static int tour_args(Director *d, const char *method, int num_args, godot_variant **args, GaitTourRequest *request) {
    if (num_args > 1) {
        set_error(d, "%s: takes 0 or 1 argument (options: Dictionary), got %d", method, num_args);
        return 0;
    }
    if (!have_runtime(d, method) || !have_scene(d, method) || !not_planning(d, method)) return 0;
    godot_dictionary options;
    if (num_args == 1) {
        if (api->godot_variant_get_type(args[0]) != GODOT_VARIANT_TYPE_DICTIONARY) {
            set_error(d, "%s: argument 1 (options) must be a Dictionary, got a %s", method,
                      type_name(api->godot_variant_get_type(args[0])));
            return 0;
        }
        options = api->godot_variant_as_dictionary(args[0]);
    } else {
        api->godot_dictionary_new(&options);
    }
    int ok = read_tour_options(d, method, &options, request);
    api->godot_dictionary_destroy(&options);
    return ok;
}

/* suggest_tour(options: Dictionary = {}) -> Array: plans a tour on this thread (it blocks
 * for the planning's seconds: a game calls start_tour instead) and returns its 16
 * keyframes (see keyframes_variant), or [] with last_error() set. */
METHOD(director_suggest_tour) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    GaitTourRequest request;
    godot_array empty;
    api->godot_array_new(&empty);
    if (!tour_args(d, "suggest_tour", num_args, args, &request)) return variant_from_array(&empty);
    GaitTour *tour = NULL;
    GaitStatus s = gait_suggest_tour(d->runtime, d->scene, &request, &tour);
    if (s != GAIT_STATUS_OK) {
        set_gait_error(d, "suggest_tour", s);
        return variant_from_array(&empty);
    }
    if (!adopt_tour(d, tour, "suggest_tour")) return variant_from_array(&empty);
    api->godot_array_destroy(&empty);
    return keyframes_variant(d, "suggest_tour");
}

/* start_tour(options: Dictionary = {}) -> bool: starts planning a tour (options as
 * suggest_tour) on a thread of its own and returns at once; poll tour_progress() each
 * frame and call finish_tour() once its state is "done" or "failed". */
METHOD(director_start_tour) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    GaitTourRequest request;
    if (!tour_args(d, "start_tour", num_args, args, &request)) return variant_bool(0);
    if (d->job.has_thread) {
        set_error(d, "start_tour: the last tour was not collected (call finish_tour() first)");
        return variant_bool(0);
    }
    d->job.runtime = d->runtime;
    d->job.scene = d->scene;
    d->job.request = request;
    d->job.tour = NULL;
    d->job.error[0] = 0;
    d->job.started_s = now_s();
    d->job.finished_s = 0;
    d->job.state = JOB_PLANNING;
    if (pthread_create(&d->job.thread, NULL, plan_thread, d) != 0) {
        d->job.state = JOB_IDLE;
        set_error(d, "start_tour: could not start the planning thread");
        return variant_bool(0);
    }
    d->job.has_thread = 1;
    return variant_bool(1);
}

/* tour_progress() -> Dictionary: {state: "idle" | "planning" | "done" | "failed",
 * elapsed_s: seconds since start_tour, progress: the share of the request's time budget
 * used, in [0, 1], or -1 without a budget (the C ABI reports no finer progress), error:
 * the failure's message or ""}. */
METHOD(director_tour_progress) {
    UNUSED_METHOD_ARGS;
    (void)num_args;
    (void)args;
    Director *d = user_data;
    pthread_mutex_lock(&d->lock);
    enum JobState state = d->job.state;
    double end = state == JOB_PLANNING ? now_s() : d->job.finished_s;
    double elapsed = state == JOB_IDLE ? 0.0 : end - d->job.started_s;
    float budget = d->job.request.time_budget_s;
    char error[ERROR_LEN];
    snprintf(error, sizeof error, "%s", state == JOB_FAILED ? d->job.error : "");
    pthread_mutex_unlock(&d->lock);
    static const char *const state_names[] = {"idle", "planning", "done", "failed"};
    double progress = -1.0;
    if (state == JOB_DONE || state == JOB_FAILED) progress = 1.0;
    else if (state == JOB_PLANNING && budget > 0) progress = elapsed / budget < 1.0 ? elapsed / budget : 1.0;
    godot_dictionary out;
    api->godot_dictionary_new(&out);
    dict_set(&out, "state", variant_cstring(state_names[state]));
    dict_set(&out, "elapsed_s", variant_real(elapsed));
    dict_set(&out, "progress", variant_real(progress));
    dict_set(&out, "error", variant_cstring(error));
    return variant_from_dict(&out);
}

/* finish_tour() -> Array: the keyframes of start_tour's tour, now the current tour (its
 * dense_path and make_animation); [] with last_error() set when planning failed. It
 * waits if the tour is still planning. */
METHOD(director_finish_tour) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    godot_array empty;
    api->godot_array_new(&empty);
    if (!check_args(d, "finish_tour", num_args, args, 0, NULL, NULL)) return variant_from_array(&empty);
    if (!d->job.has_thread) {
        set_error(d, "finish_tour: no tour was started (start_tour)");
        return variant_from_array(&empty);
    }
    GaitStatus failed = GAIT_STATUS_OK;
    GaitTour *tour = join_job(d, &failed);
    if (failed || !tour) return variant_from_array(&empty);
    if (!adopt_tour(d, tour, "finish_tour")) return variant_from_array(&empty);
    api->godot_array_destroy(&empty);
    return keyframes_variant(d, "finish_tour");
}

static int have_tour(Director *d, const char *method) {
    if (d->tour) return 1;
    set_error(d, "%s: no tour yet (suggest_tour, or start_tour and finish_tour)", method);
    return 0;
}

/* keyframes() -> Array: the current tour's keyframes again (as suggest_tour returned). */
METHOD(director_keyframes) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    godot_array empty;
    api->godot_array_new(&empty);
    if (!check_args(d, "keyframes", num_args, args, 0, NULL, NULL) || !have_tour(d, "keyframes"))
        return variant_from_array(&empty);
    api->godot_array_destroy(&empty);
    return keyframes_variant(d, "keyframes");
}

/* dense_path() -> Array: the current tour's dense path, one camera Transform per frame
 * (151 by default, over duration() seconds at equal steps). */
METHOD(director_dense_path) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    godot_array out;
    api->godot_array_new(&out);
    if (check_args(d, "dense_path", num_args, args, 0, NULL, NULL) && have_tour(d, "dense_path"))
        for (uint32_t i = 0; i < d->dense_count; i++) array_push(&out, variant_pose_transform(&d->dense[i]));
    return variant_from_array(&out);
}

/* dense_poses() -> Array: the same frames as the C ABI gives them, each a PoolRealArray
 * [x, y, z, yaw, pitch] (meters, radians), for checking the conversion. */
METHOD(director_dense_poses) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    godot_array out;
    api->godot_array_new(&out);
    if (check_args(d, "dense_poses", num_args, args, 0, NULL, NULL) && have_tour(d, "dense_poses")) {
        for (uint32_t i = 0; i < d->dense_count; i++) {
            godot_pool_real_array pose;
            api->godot_pool_real_array_new(&pose);
            const float parts[5] = {d->dense[i].x, d->dense[i].y, d->dense[i].z, d->dense[i].yaw, d->dense[i].pitch};
            for (int j = 0; j < 5; j++) api->godot_pool_real_array_append(&pose, parts[j]);
            godot_variant v;
            api->godot_variant_new_pool_real_array(&v, &pose);
            api->godot_pool_real_array_destroy(&pose);
            array_push(&out, v);
        }
    }
    return variant_from_array(&out);
}

/* duration() -> float: the current tour's length in seconds (0 without a tour). */
METHOD(director_duration) {
    UNUSED_METHOD_ARGS;
    (void)num_args;
    (void)args;
    Director *d = user_data;
    return variant_real(d->tour ? d->duration_s : 0.0);
}

/* sample(seconds: float) -> Transform: the camera at `seconds` into the current tour
 * (gait_tour_sample: linear position, slerped orientation, clamped to the tour). */
METHOD(director_sample) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    static const godot_variant_type types[] = {GODOT_VARIANT_TYPE_REAL};
    static const char *const names[] = {"seconds"};
    if (!check_args(d, "sample", num_args, args, 1, types, names) || !have_tour(d, "sample")) return variant_nil();
    GaitPose pose;
    GaitStatus s = gait_tour_sample(d->tour, (float)api->godot_variant_as_real(args[0]), &pose);
    if (s != GAIT_STATUS_OK) {
        set_gait_error(d, "sample", s);
        return variant_nil();
    }
    return variant_pose_transform(&pose);
}

/* suggest_shots(k: int) -> Array: the k best distinct still views, best first, each
 * {transform, score} (score: the aesthetic score in [0, 1]); [] with last_error() set on
 * failure. */
METHOD(director_suggest_shots) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    static const godot_variant_type types[] = {GODOT_VARIANT_TYPE_INT};
    static const char *const names[] = {"k"};
    godot_array out;
    api->godot_array_new(&out);
    if (!check_args(d, "suggest_shots", num_args, args, 1, types, names) || !have_runtime(d, "suggest_shots") ||
        !have_scene(d, "suggest_shots"))
        return variant_from_array(&out);
    int64_t k = api->godot_variant_as_int(args[0]);
    if (k < 1 || k > GAIT_MAX_SHOTS) {
        set_error(d, "suggest_shots: k is %lld (allowed: 1..=%d)", (long long)k, GAIT_MAX_SHOTS);
        return variant_from_array(&out);
    }
    GaitShotsRequest request = {sizeof request};
    request.k = (uint32_t)k;
    GaitShots *shots = NULL;
    GaitStatus s = gait_suggest_shots(d->runtime, d->scene, &request, &shots);
    if (s != GAIT_STATUS_OK) {
        set_gait_error(d, "suggest_shots", s);
        return variant_from_array(&out);
    }
    uint32_t count = 0;
    s = gait_shots_count(shots, &count);
    for (uint32_t i = 0; s == GAIT_STATUS_OK && i < count; i++) {
        GaitShot shot = {sizeof shot};
        s = gait_shot(shots, i, &shot);
        if (s != GAIT_STATUS_OK) break;
        godot_dictionary sd;
        api->godot_dictionary_new(&sd);
        dict_set(&sd, "transform", variant_pose_transform(&shot.pose));
        dict_set(&sd, "score", variant_real(shot.score));
        array_push(&out, variant_from_dict(&sd));
    }
    if (s != GAIT_STATUS_OK) set_gait_error(d, "suggest_shots", s);
    gait_shots_free(shots);
    return variant_from_array(&out);
}

/* add_exclusion(transform: Transform, radius: float) -> bool: later tours and shots keep
 * away from this camera (its position and view direction; roll is ignored) by `radius`
 * in normalized pose units, (0, 4.2]; GAIT trains with 0.3..1.3. At most 4 at once. */
METHOD(director_add_exclusion) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    static const godot_variant_type types[] = {GODOT_VARIANT_TYPE_TRANSFORM, GODOT_VARIANT_TYPE_REAL};
    static const char *const names[] = {"transform", "radius"};
    if (!check_args(d, "add_exclusion", num_args, args, 2, types, names) || !have_scene(d, "add_exclusion"))
        return variant_bool(0);
    godot_transform t = api->godot_variant_as_transform(args[0]);
    GaitPose pose = godot_to_pose(&t);
    GaitStatus s = gait_exclusion_add(d->scene, &pose, (float)api->godot_variant_as_real(args[1]), NULL);
    if (s != GAIT_STATUS_OK) {
        set_gait_error(d, "add_exclusion", s);
        return variant_bool(0);
    }
    return variant_bool(1);
}

/* clear_exclusions() -> bool: removes every exclusion of the scene. */
METHOD(director_clear_exclusions) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    if (!check_args(d, "clear_exclusions", num_args, args, 0, NULL, NULL) || !have_scene(d, "clear_exclusions"))
        return variant_bool(0);
    GaitStatus s = gait_exclusion_clear(d->scene);
    if (s != GAIT_STATUS_OK) {
        set_gait_error(d, "clear_exclusions", s);
        return variant_bool(0);
    }
    return variant_bool(1);
}

/* exclusion_count() -> int: the scene's active exclusions, 0..=4 (remembered tours
 * included). */
METHOD(director_exclusion_count) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    if (!check_args(d, "exclusion_count", num_args, args, 0, NULL, NULL) || !have_scene(d, "exclusion_count"))
        return variant_int(0);
    uint32_t count = 0;
    GaitStatus s = gait_exclusion_count(d->scene, &count);
    if (s != GAIT_STATUS_OK) set_gait_error(d, "exclusion_count", s);
    return variant_int(count);
}

/* last_error() -> String: the message of the last failed call ("" before any). */
METHOD(director_last_error) {
    UNUSED_METHOD_ARGS;
    (void)num_args;
    (void)args;
    Director *d = user_data;
    return variant_cstring(d->error);
}

/* Calls `object.method(args...)` through Godot's method binds; consumes nothing. */
static godot_variant call_method(const char *class_name, const char *method, godot_object *object,
                                 const godot_variant **args, int count) {
    godot_method_bind *bind = api->godot_method_bind_get_method(class_name, method);
    godot_variant_call_error error;
    return api->godot_method_bind_call(bind, object, args, count, &error);
}

/* make_animation(camera_path: NodePath) -> Animation: the current tour as one transform
 * track on `camera_path` (relative to the AnimationPlayer's root node), a key per dense
 * frame (position, rotation as a quaternion, unit scale), length the tour's duration;
 * Godot interpolates between the keys as gait_tour_sample does (linear position,
 * slerped rotation). null with last_error() set without a tour. */
METHOD(director_make_animation) {
    UNUSED_METHOD_ARGS;
    Director *d = user_data;
    static const godot_variant_type types[] = {GODOT_VARIANT_TYPE_NODE_PATH};
    static const char *const names[] = {"camera_path"};
    if (!check_args(d, "make_animation", num_args, args, 1, types, names) || !have_tour(d, "make_animation"))
        return variant_nil();
    godot_class_constructor construct = api->godot_get_class_constructor("Animation");
    godot_object *animation = construct ? construct() : NULL;
    if (!animation) {
        set_error(d, "make_animation: this Godot has no Animation class");
        return variant_nil();
    }
    /* Owned by the returned Variant from here on (Animation is a Reference). */
    godot_variant result;
    api->godot_variant_new_object(&result, animation);

    godot_variant track_type = variant_int(1); /* Animation.TYPE_TRANSFORM (TYPE_VALUE is 0) */
    const godot_variant *add_args[] = {&track_type};
    godot_variant track = call_method("Animation", "add_track", animation, add_args, 1);
    godot_node_path path = api->godot_variant_as_node_path(args[0]); /* a String converts */
    godot_variant path_variant;
    api->godot_variant_new_node_path(&path_variant, &path);
    const godot_variant *path_args[] = {&track, &path_variant};
    godot_variant ignored = call_method("Animation", "track_set_path", animation, path_args, 2);
    api->godot_variant_destroy(&ignored);

    godot_variant unit_scale = variant_vector3(1, 1, 1);
    for (uint32_t i = 0; i < d->dense_count; i++) {
        float t = d->dense_count > 1 ? d->duration_s * (float)i / (float)(d->dense_count - 1) : 0.0f;
        godot_quat q;
        pose_to_godot(&d->dense[i], NULL, &q);
        godot_variant time = variant_real(t);
        godot_variant location = variant_vector3(d->dense[i].x, d->dense[i].y, d->dense[i].z);
        godot_variant rotation;
        api->godot_variant_new_quat(&rotation, &q);
        const godot_variant *key_args[] = {&track, &time, &location, &rotation, &unit_scale};
        ignored = call_method("Animation", "transform_track_insert_key", animation, key_args, 5);
        api->godot_variant_destroy(&ignored);
        api->godot_variant_destroy(&rotation);
        api->godot_variant_destroy(&location);
        api->godot_variant_destroy(&time);
    }
    godot_variant length = variant_real(d->duration_s);
    const godot_variant *length_args[] = {&length};
    ignored = call_method("Animation", "set_length", animation, length_args, 1);
    api->godot_variant_destroy(&ignored);

    api->godot_variant_destroy(&length);
    api->godot_variant_destroy(&unit_scale);
    api->godot_variant_destroy(&path_variant);
    api->godot_node_path_destroy(&path);
    api->godot_variant_destroy(&track);
    api->godot_variant_destroy(&track_type);
    return result;
}

/* version() -> String: the runtime library's version and ABI, e.g. "0.1.0 (ABI 10)". */
METHOD(director_version) {
    UNUSED_METHOD_ARGS;
    (void)num_args;
    (void)args;
    (void)user_data;
    char text[64];
    snprintf(text, sizeof text, "%s (ABI %u)", gait_version(), gait_abi_version());
    return variant_cstring(text);
}

/* ---------------------------------------------------------------- registration */

void GDN_EXPORT godot_gdnative_init(godot_gdnative_init_options *options) {
    api = options->api_struct;
    for (unsigned i = 0; i < api->num_extensions; i++)
        if (api->extensions[i]->type == GDNATIVE_EXT_NATIVESCRIPT)
            nativescript = (const godot_gdnative_ext_nativescript_api_struct *)api->extensions[i];
}

void GDN_EXPORT godot_gdnative_terminate(godot_gdnative_terminate_options *options) {
    (void)options;
    api = NULL;
    nativescript = NULL;
}

void GDN_EXPORT godot_nativescript_init(void *handle) {
    if (!nativescript) return;
    godot_instance_create_func create = {director_new, NULL, NULL};
    godot_instance_destroy_func destroy = {director_free, NULL, NULL};
    nativescript->godot_nativescript_register_class(handle, "GaitDirector", "Reference", create, destroy);
    static const struct {
        const char *name;
        godot_variant (*method)(godot_object *, void *, void *, int, godot_variant **);
    } methods[] = {
        {"open_scene", director_open_scene},
        {"add_mesh", director_add_mesh},
        {"build_scene", director_build_scene},
        {"scene_info", director_scene_info},
        {"suggest_tour", director_suggest_tour},
        {"start_tour", director_start_tour},
        {"tour_progress", director_tour_progress},
        {"finish_tour", director_finish_tour},
        {"keyframes", director_keyframes},
        {"dense_path", director_dense_path},
        {"dense_poses", director_dense_poses},
        {"duration", director_duration},
        {"sample", director_sample},
        {"suggest_shots", director_suggest_shots},
        {"add_exclusion", director_add_exclusion},
        {"clear_exclusions", director_clear_exclusions},
        {"exclusion_count", director_exclusion_count},
        {"last_error", director_last_error},
        {"make_animation", director_make_animation},
        {"version", director_version},
    };
    godot_method_attributes attributes = {GODOT_METHOD_RPC_MODE_DISABLED};
    for (size_t i = 0; i < sizeof methods / sizeof methods[0]; i++) {
        godot_instance_method m = {methods[i].method, NULL, NULL};
        nativescript->godot_nativescript_register_method(handle, "GaitDirector", methods[i].name, attributes, m);
    }
}

/* landsight C API (C99): the flow pipeline (surface roughness eps* and divergence per frame pair)
 * and the appearance model (eps-hat of a still image, its grid and the landing cell), in the
 * shape an autopilot module written in C uses them: opaque handles, plain structs, a status code
 * from every call and a message saying what went wrong.
 *
 * Results are those of the C++ library: a flow handle gives what `landsight flow` prints for the
 * same frames (landsight::FlowPipeline, configured as the command configures it), and a model
 * handle what `landsight predict` prints (landsight::judge_frame).
 *
 * Errors. Every function returns an ls_status, except the destroy functions (void, NULL is a
 * no-op) and the string getters below. On failure nothing is written to the caller's outputs
 * (a handle's state is left as it was) and a message naming the problem is kept:
 *   - ls_flow_last_error(flow) / ls_model_last_error(model): the message of the last call on
 *     that handle, "" when it succeeded;
 *   - ls_last_error(): the message of the last call made by the calling thread (thread-local),
 *     "" when it succeeded; the only place the failure of a create/load call, or of a call
 *     given a NULL handle, can be read.
 * The strings are never NULL and stay valid until the next call on the same handle (per-handle
 * messages) or in the same thread (ls_last_error). No C++ exception ever leaves a function of
 * this API.
 *
 * Threads. A handle has no internal locking: use each handle from one thread at a time (one
 * handle per thread). Separate handles share nothing mutable and may be used concurrently from
 * different threads. ls_last_error() is per thread.
 *
 * Frames. A frame is a caller-owned buffer, read during the call only (the flow handle keeps
 * its own copy of the previous frame), in one of two layouts:
 *   - LS_PIXEL_GREY: 1 byte per pixel;
 *   - LS_PIXEL_UYVY: YUV 4:2:2 as the AR.Drone 2 / Bebop cameras deliver it, 2 bytes per pixel,
 *     U0 Y0 V0 Y1 | U2 Y2 V2 Y3 ... (chroma U on even columns, V on odd); the width must be even.
 * Rows are `stride` bytes apart (stride >= width * bytes per pixel), so a sub-image of a larger
 * buffer is a frame too. Sides are 1..65535 px.
 *
 * Axes: those of the library (landsight/camera.h): x to the right in the image, y down, z along
 * the optical axis towards the ground. Gyro rates are about these axes, in rad/s.
 */
#ifndef LANDSIGHT_LANDSIGHT_H
#define LANDSIGHT_LANDSIGHT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------------------------ */
/* Status codes. */

typedef enum ls_status {
  LS_OK = 0,
  /* A NULL pointer where one is required, a size or number out of range, a NaN or infinity
   * where a finite number is required, an unknown enum value or backend name. */
  LS_INVALID_ARGUMENT = 1,
  /* A file is missing or cannot be read (preset file, model file). */
  LS_IO_ERROR = 2,
  /* The preset is not valid: unknown preset name, TOML syntax error, unknown key, bad value. */
  LS_BAD_PRESET = 3,
  /* The model file is not a valid landsight model (wrong magic, version, truncated, checksum,
   * inconsistent sections). */
  LS_BAD_MODEL = 4,
  /* The frame does not fit: not the flow handle's size, smaller than the model's patch or a
   * grid cell smaller than one patch, odd UYVY width, or a pixel layout the model cannot be fed
   * from (e.g. a grey frame for a colour model). */
  LS_BAD_FRAME = 5,
  /* The backend is known but not compiled into this library or not usable on this machine. */
  LS_BACKEND_UNAVAILABLE = 6,
  /* Memory ran out. */
  LS_OUT_OF_MEMORY = 7,
  /* Anything else (a bug): the message says what. */
  LS_INTERNAL = 8
} ls_status;

/* The status's name, e.g. "LS_BAD_FRAME" ("LS_UNKNOWN_STATUS" for a value not listed). */
const char* ls_status_name(ls_status status);

/* The message of the last call made by this thread, "" when it succeeded (see the top). */
const char* ls_last_error(void);

/* ------------------------------------------------------------------------------------------ */
/* Frames. */

typedef enum ls_pixel_format {
  LS_PIXEL_GREY = 0, /* 1 byte per pixel */
  LS_PIXEL_UYVY = 1  /* 2 bytes per pixel, U Y V Y per pixel pair */
} ls_pixel_format;

typedef struct ls_frame {
  const uint8_t* data;    /* pixel (0, 0) */
  int width;              /* px */
  int height;             /* px */
  size_t stride;          /* bytes from one row to the next */
  ls_pixel_format format;
} ls_frame;

/* Tri-state answers: obstacle and safe are unknown without a threshold. */
#define LS_UNKNOWN (-1)

/* ------------------------------------------------------------------------------------------ */
/* Flow: FAST corners -> Lucas-Kanade tracking -> de-rotation by the gyro -> RANSAC fit of the
 * flow field of a flat ground, for each pair of consecutive frames fed. */

typedef struct ls_flow ls_flow;

typedef struct ls_camera {
  int width;   /* frame size in px: every frame fed must have it; at least the tracker's */
  int height;  /* minimum (7 px, and the preset's LK window) */
  /* Intrinsics in px overriding the preset's ([camera] fx, fy, cx, cy); 0 = keep the preset's.
   * cx, cy negative = image centre ((width - 1) / 2, (height - 1) / 2), as in the presets. */
  double fx;
  double fy;
  double cx;
  double cy;
} ls_camera;

typedef struct ls_flow_result {
  /* 1 when the call fed the second frame of a pair (every frame but the first after
   * ls_flow_create or ls_flow_reset); 0: no pair yet, every other field is 0. */
  int has_result;
  /* 1 when the fit succeeded; 0 when it was degenerate (too few tracked points): then eps and
   * divergence are 0, as `landsight flow` prints them. */
  int valid;
  uint64_t frame;  /* index of the pair's first frame: frames fed since ls_flow_create, from 0 */
  int corners;     /* corners selected in the first frame */
  int tracked;     /* of those, tracked into the second */
  int inliers_u;   /* RANSAC inliers of the u and v fits */
  int inliers_v;
  double eps_u;    /* px per frame: mean absolute residual of the u fit */
  double eps_v;    /* px per frame */
  double eps;      /* eps* = eps_u + eps_v, px per frame: the surface roughness */
  double divergence;       /* V_z / h in 1/s, positive when approaching the ground; 0 if !valid */
  double dt;               /* s: the interval the pair was processed with */
  double approach_speed;   /* m/s: divergence * height (the height given with the second frame);
                              NaN when the height is unknown or the fit not valid */
} ls_flow_result;

/* Creates a flow handle.
 *   preset:  "landsight" (measured defaults), "paper" (the paper's settings), "ardrone2" (the
 *            flown code's) (built in) or a path to a .toml preset (anything containing '/' or
 *            ending in ".toml"); NULL = "landsight". Gives every stage's parameters and fps.
 *   camera:  frame size and intrinsics (required).
 *   backend: "auto" (per stage the fastest port here), "scalar", "sse41", "avx2", "avx512",
 *            "neon", "opencl"; NULL = the library default, as the command without --backend
 *            (LANDSIGHT_BACKEND when set, else the build default, normally auto). A named
 *            backend runs the stages that have a port to it, the others run scalar.
 * The RANSAC seed is 1, the command's default: the pair starting at frame i uses seed 1 + i.
 * Statuses: LS_INVALID_ARGUMENT (NULL camera/out, bad size or intrinsics, unknown backend
 * name), LS_IO_ERROR (preset file missing), LS_BAD_PRESET, LS_BACKEND_UNAVAILABLE. */
ls_status ls_flow_create(const char* preset, const ls_camera* camera, const char* backend,
                         ls_flow** out);

void ls_flow_destroy(ls_flow* flow);

/* Feeds the next frame, with the time it was taken.
 *   time_s:   timestamp in s; the pair's interval is time_s minus the previous frame's (it must
 *             increase); NaN for either frame = 1 / fps of the preset.
 *   gyro:     3 rates (wx, wy, wz) in rad/s at this frame, or NULL = unknown. A pair is
 *             de-rotated by the mean of its two frames' rates, or by the one that is known, or
 *             not at all (as `landsight flow --log` does with the log's rows of both frames).
 *   height_m: height above the ground in m (> 0), or NaN = unknown; only for approach_speed.
 *   result:   written on success (may be NULL: read it later with ls_flow_get_result).
 * The first frame (after create or reset) gives has_result = 0 and LS_OK.
 * Statuses: LS_INVALID_ARGUMENT (NULL flow/frame/data, a NaN or infinite gyro rate, a time not
 * after the previous frame's, a height <= 0, bad stride or format), LS_BAD_FRAME (a size other
 * than the camera's, odd UYVY width). On failure the handle still holds the previous frame. */
ls_status ls_flow_feed(ls_flow* flow, const ls_frame* frame, double time_s, const double* gyro,
                       double height_m, ls_flow_result* result);

/* The same with the interval given directly: dt_s > 0 seconds since the previous frame, or NaN
 * = 1 / fps of the preset (ignored, but checked, for the first frame). */
ls_status ls_flow_feed_dt(ls_flow* flow, const ls_frame* frame, double dt_s, const double* gyro,
                          double height_m, ls_flow_result* result);

/* The result of the last successful feed (has_result = 0 before any pair). */
ls_status ls_flow_get_result(const ls_flow* flow, ls_flow_result* result);

/* Forgets the previous frame (after a gap in the video): the next frame starts a new pair.
 * Frame numbering (ls_flow_result.frame) goes on. */
ls_status ls_flow_reset(ls_flow* flow);

/* The message of the last call on `flow` ("" when it succeeded; for NULL: ls_last_error()). */
const char* ls_flow_last_error(const ls_flow* flow);

/* ------------------------------------------------------------------------------------------ */
/* Appearance: a model (.lsm, `landsight train` or `landsight model import-paparazzi`) judges a
 * still image by its texton histogram: eps-hat (the roughness the flow would measure), the Naive
 * Bayes entropy, and per cell of a grid the landing choice (the hovering case). */

typedef struct ls_model ls_model;

/* Pixel format a model was learned on; it decides which frames it can judge:
 *   grey: a grey frame, or a UYVY frame's luma;   uyvy: a UYVY frame as it is;
 *   yuv:  a UYVY frame (each pixel gets its pair's U and V);   bgr: no frame of this API. */
typedef enum ls_model_format {
  LS_MODEL_GREY = 0,
  LS_MODEL_BGR = 1,
  LS_MODEL_YUV = 2,
  LS_MODEL_UYVY = 3
} ls_model_format;

typedef struct ls_model_info {
  ls_model_format format;
  int textons;            /* dictionary size */
  int patch_size;         /* px: the smallest frame (and grid cell) side it can judge */
  int patches_per_image;  /* K: patch positions drawn per image (and per cell) */
  int has_classifier;     /* 1 when the model has a Naive Bayes classifier (entropy) */
  int has_novelty;        /* 1 when the model has the novelty of its training histograms */
  int has_threshold;      /* 1 when the model carries an obstacle threshold on eps-hat */
  double threshold;       /* that threshold, the one judging applies by default: the model's
                             appearance threshold (chosen on its training samples), else its
                             roughness threshold (px per frame); NaN when has_threshold = 0 */
} ls_model_info;

/* Loads a model file.
 *   backend: of the texton stage (K random positions) and the segment stage (every position),
 *   as for ls_flow_create (every backend gives the same result).
 * Statuses: LS_INVALID_ARGUMENT (NULL path/out, unknown backend name), LS_IO_ERROR (missing or
 * unreadable file), LS_BAD_MODEL, LS_BACKEND_UNAVAILABLE. */
ls_status ls_model_load(const char* path, const char* backend, ls_model** out);

void ls_model_destroy(ls_model* model);

ls_status ls_model_get_info(const ls_model* model, ls_model_info* info);

#define LS_EVERY_POSITION (-1)

typedef struct ls_judge_options {
  int grid_rows;   /* a grid_rows x grid_cols grid (the paper's 3 x 3); 0 x 0 = no grid */
  int grid_cols;
  int patches;     /* per image and per cell: 0 = the model's way (every position for a model
                      trained to judge so, the landsight preset's; else its K),
                      LS_EVERY_POSITION = every position (deterministic; entropy and novelty
                      from the model's K random positions), else a number >= 1 */
  uint64_t seed;   /* the whole image draws from seed, cell i from seed + 1 + i */
  double threshold;  /* obstacle threshold on eps-hat; NaN = the model's (unknown without) */
  double height_m;   /* height above the ground in m (> 0) for the landing move; NaN = unknown */
  double fx, fy;     /* px, for the landing move */
  double cx, cy;     /* px, principal point for the landing offsets; negative = image centre */
  double neighbour_weight;  /* the landing cell: among the safe cells the lowest risk = eps-hat +
                               this x its roughest neighbour's eps-hat; 0 = the paper's lowest
                               cell; finite, >= 0 */
} ls_judge_options;

/* Fills the defaults, those of `landsight predict`: no grid, the model's way of judging, seed 1, the model's
 * threshold, height unknown, the default ("landsight") preset's camera (fx 343.1211, fy 348.5053,
 * centre; the same as "paper") and landing rule (neighbour_weight 0.5; "paper": 0). */
ls_status ls_judge_options_init(ls_judge_options* options);

typedef struct ls_judgement {
  double eps_hat;   /* regression of the texton histogram: px per frame */
  double entropy;   /* bits, of the Naive Bayes posterior; 0 without a classifier */
  int patches;      /* patch positions the histogram counted */
  int obstacle;     /* 1 = eps_hat > threshold, 0 = not, LS_UNKNOWN = no threshold */
  double novelty;   /* distance of the histogram to the model's training histograms, 1 = the
                       95th percentile of held-out training frames (above ~1: unfamiliar, learn
                       again); NaN for a model without one (format version 1, imported) */
} ls_judgement;

typedef struct ls_landing {
  int row, col;         /* the chosen cell: among the safe cells the lowest risk (ties: lowest
                           row-major index; with no safe cell the lowest risk of all) */
  int index;            /* row * grid_cols + col */
  int safe;             /* 1 = its eps-hat < threshold, 0 = no cell is safe, LS_UNKNOWN = no
                           threshold (the lowest cell is still reported) */
  double eps_hat;       /* its eps-hat */
  double offset_x_px;   /* cell centre - principal point, px (+x right in the image) */
  double offset_y_px;   /* px (+y down in the image) */
  double move_x_m;      /* offset * height / f, m; 0 when no cell is safe; NaN when the height
                           is unknown */
  double move_y_m;
  double risk;          /* eps_hat + neighbour_weight x its roughest neighbour's eps-hat */
} ls_landing;

typedef struct ls_frame_judgement {
  ls_judgement whole;   /* the whole frame */
  double threshold;     /* the threshold applied; NaN when none */
  int grid_rows;        /* as asked (0 without a grid) */
  int grid_cols;
  int has_landing;      /* 1 with a grid */
  ls_landing landing;   /* when has_landing */
} ls_frame_judgement;

/* Judges one frame (options NULL = ls_judge_options_init's defaults). The frame is converted to
 * what the model needs (see ls_model_format; the camera's own Y, U and V bytes are rearranged,
 * never colour-converted), as `landsight predict` converts a raw UYVY frame; a frame the model
 * cannot be fed from is LS_BAD_FRAME.
 * Statuses: LS_INVALID_ARGUMENT (NULL model/frame/data/out, bad options), LS_BAD_FRAME. */
ls_status ls_judge(ls_model* model, const ls_frame* frame, const ls_judge_options* options,
                   ls_frame_judgement* out);

/* One cell of the last successful ls_judge with a grid (row-major as in the grid).
 * LS_INVALID_ARGUMENT when there is no such judgement or cell. */
ls_status ls_judge_cell(const ls_model* model, int row, int col, ls_judgement* out);

/* The message of the last call on `model` ("" when it succeeded; for NULL: ls_last_error()). */
const char* ls_model_last_error(const ls_model* model);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* LANDSIGHT_LANDSIGHT_H */

/* flow_and_land: the landsight C API as an autopilot module uses it, in plain C99.
 *
 *   flow_and_land [options] FRAMES_DIR
 *     --preset NAME|FILE   flow parameters (default paper)
 *     --backend NAME       auto, scalar, sse41, avx2, neon, opencl (default: the library's)
 *     --size WxH           size of raw *.uyvy frames (required for them)
 *     --model MODEL        judge the last frame with this model (.lsm) and print the landing cell
 *     --grid RxC           landing grid (default 3x3)
 *     --threshold T        obstacle threshold on eps-hat (default: the model's)
 *     --height M           height above the ground in m, for the landing move
 *
 * Reads the frames of FRAMES_DIR in name order: binary PGM (P5, 8-bit; `landsight sample DIR
 * --format pgm`) or raw UYVY (*.uyvy, U Y V Y per pixel pair; `landsight sample DIR --format
 * uyvy`), feeds them to a flow handle at the preset's frame rate and prints one CSV row per frame
 * pair in the columns of `landsight flow` (frame = the pair's first frame's index), then, with
 * --model, a blank line and the judgement of the last frame. Exits 1 on any error, with the
 * API's message on stderr.
 */
#define _POSIX_C_SOURCE 200809L

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "landsight/landsight.h"

typedef struct {
  unsigned char* pixels;
  int width, height;
  ls_pixel_format format;
} frame_buffer;

/* Prints the API's status and message (which names the function and the problem); `frame`
 * names the frame file when there is one. Returns the exit code. */
static int fail_status(const char* frame, ls_status status, const char* message) {
  if (frame != NULL) {
    fprintf(stderr, "flow_and_land: %s: %s: %s\n", frame, ls_status_name(status), message);
  } else {
    fprintf(stderr, "flow_and_land: %s: %s\n", ls_status_name(status), message);
  }
  return 1;
}

static int ends_with(const char* s, const char* suffix) {
  size_t n = strlen(s), m = strlen(suffix);
  return n >= m && strcmp(s + n - m, suffix) == 0;
}

static int compare_names(const void* a, const void* b) {
  return strcmp(*(const char* const*)a, *(const char* const*)b);
}

/* The names of the .pgm and .uyvy files of `dir`, sorted; NULL on error. */
static char** list_frames(const char* dir, size_t* count) {
  DIR* d = opendir(dir);
  struct dirent* e;
  char** names = NULL;
  size_t n = 0, cap = 0;
  if (d == NULL) return NULL;
  while ((e = readdir(d)) != NULL) {
    if (e->d_name[0] == '.') continue;
    if (!ends_with(e->d_name, ".pgm") && !ends_with(e->d_name, ".uyvy")) continue;
    if (n == cap) {
      char** grown;
      cap = cap ? cap * 2 : 64;
      grown = (char**)realloc(names, cap * sizeof *names);
      if (grown == NULL) break;
      names = grown;
    }
    names[n] = (char*)malloc(strlen(e->d_name) + 1);
    if (names[n] == NULL) break;
    strcpy(names[n], e->d_name);
    ++n;
  }
  closedir(d);
  if (names != NULL) qsort(names, n, sizeof *names, compare_names);
  *count = n;
  return names;
}

static void free_names(char** names, size_t count) {
  size_t i;
  for (i = 0; i < count; ++i) free(names[i]);
  free(names);
}

/* Reads a whole file; NULL on error. */
static unsigned char* read_file(const char* path, long* size) {
  FILE* f = fopen(path, "rb");
  unsigned char* data;
  long n;
  if (f == NULL) return NULL;
  if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
    fclose(f);
    return NULL;
  }
  data = (unsigned char*)malloc(n > 0 ? (size_t)n : 1);
  if (data != NULL && fread(data, 1, (size_t)n, f) != (size_t)n) {
    free(data);
    data = NULL;
  }
  fclose(f);
  *size = n;
  return data;
}

/* One PGM header field (skipping white space and # comments); -1 on error. */
static long pgm_field(const unsigned char* d, long size, long* pos) {
  long v = 0;
  int digits = 0;
  while (*pos < size) {
    if (d[*pos] == '#') {
      while (*pos < size && d[*pos] != '\n') ++*pos;
    } else if (d[*pos] == ' ' || d[*pos] == '\t' || d[*pos] == '\r' || d[*pos] == '\n') {
      ++*pos;
    } else {
      break;
    }
  }
  while (*pos < size && d[*pos] >= '0' && d[*pos] <= '9' && digits < 9) {
    v = v * 10 + (d[*pos] - '0');
    ++*pos;
    ++digits;
  }
  return digits > 0 ? v : -1;
}

/* Loads a frame: binary PGM, or raw UYVY of width x height. 0 on success. */
static int load_frame(const char* path, int uyvy_width, int uyvy_height, frame_buffer* out) {
  long size = 0, pos = 2, w, h, maxval;
  unsigned char* data = read_file(path, &size);
  if (data == NULL) {
    fprintf(stderr, "flow_and_land: cannot read '%s'\n", path);
    return 1;
  }
  if (ends_with(path, ".uyvy")) {
    if (uyvy_width <= 0 || size != (long)uyvy_width * uyvy_height * 2) {
      fprintf(stderr, "flow_and_land: '%s' has %ld bytes, not the %ld of a %dx%d UYVY frame (--size WxH)\n", path,
              size, (long)uyvy_width * uyvy_height * 2, uyvy_width, uyvy_height);
      free(data);
      return 1;
    }
    out->pixels = data;
    out->width = uyvy_width;
    out->height = uyvy_height;
    out->format = LS_PIXEL_UYVY;
    return 0;
  }
  if (size < 2 || data[0] != 'P' || data[1] != '5' || (w = pgm_field(data, size, &pos)) <= 0 ||
      (h = pgm_field(data, size, &pos)) <= 0 || (maxval = pgm_field(data, size, &pos)) != 255 || pos >= size ||
      size - (pos + 1) != w * h) {
    fprintf(stderr, "flow_and_land: '%s' is not a binary 8-bit PGM (P5, maxval 255) of its stated size\n", path);
    free(data);
    return 1;
  }
  /* One white space byte ends the header. */
  memmove(data, data + pos + 1, (size_t)(w * h));
  out->pixels = data;
  out->width = (int)w;
  out->height = (int)h;
  out->format = LS_PIXEL_GREY;
  return 0;
}

static int parse_pair(const char* text, int* a, int* b) {
  char extra;
  return sscanf(text, "%dx%d%c", a, b, &extra) == 2 && *a > 0 && *b > 0;
}

static const char* tristate(int v) { return v == LS_UNKNOWN ? "unknown" : (v ? "yes" : "no"); }

int main(int argc, char** argv) {
  const char* preset = NULL;
  const char* backend = NULL;
  const char* model_path = NULL;
  const char* dir = NULL;
  int uyvy_w = 0, uyvy_h = 0, grid_rows = 3, grid_cols = 3;
  double threshold = NAN, height = NAN;
  char** names;
  size_t count = 0, i;
  char path[4096];
  ls_flow* flow = NULL;
  ls_status st;
  frame_buffer last = {NULL, 0, 0, LS_PIXEL_GREY};
  int rc = 0, a;

  for (a = 1; a < argc; ++a) {
    const char* arg = argv[a];
    const char* value = a + 1 < argc ? argv[a + 1] : NULL;
    if (arg[0] != '-') {
      dir = arg;
      continue;
    }
    if (value == NULL) {
      fprintf(stderr, "flow_and_land: %s needs a value\n", arg);
      return 1;
    }
    ++a;
    if (strcmp(arg, "--preset") == 0) {
      preset = value;
    } else if (strcmp(arg, "--backend") == 0) {
      backend = value;
    } else if (strcmp(arg, "--model") == 0) {
      model_path = value;
    } else if (strcmp(arg, "--size") == 0) {
      if (!parse_pair(value, &uyvy_w, &uyvy_h)) {
        fprintf(stderr, "flow_and_land: --size '%s' is not WIDTHxHEIGHT\n", value);
        return 1;
      }
    } else if (strcmp(arg, "--grid") == 0) {
      if (!parse_pair(value, &grid_rows, &grid_cols)) {
        fprintf(stderr, "flow_and_land: --grid '%s' is not ROWSxCOLS\n", value);
        return 1;
      }
    } else if (strcmp(arg, "--threshold") == 0) {
      threshold = strtod(value, NULL);
    } else if (strcmp(arg, "--height") == 0) {
      height = strtod(value, NULL);
    } else {
      fprintf(stderr, "flow_and_land: unknown option %s\n", arg);
      return 1;
    }
  }
  if (dir == NULL) {
    fprintf(stderr, "usage: flow_and_land [--preset P] [--backend B] [--size WxH] [--model M] [--grid RxC] "
                    "[--threshold T] [--height M] FRAMES_DIR\n");
    return 1;
  }
  names = list_frames(dir, &count);
  if (names == NULL || count == 0) {
    fprintf(stderr, "flow_and_land: no .pgm or .uyvy frames in '%s'\n", dir);
    free_names(names, count);
    return 1;
  }

  printf("frame,corners,tracked,inliers_u,inliers_v,eps_u,eps_v,eps,div,valid\n");
  for (i = 0; i < count && rc == 0; ++i) {
    frame_buffer fb;
    ls_frame frame;
    ls_flow_result r;
    snprintf(path, sizeof path, "%s/%s", dir, names[i]);
    if (load_frame(path, uyvy_w, uyvy_h, &fb) != 0) {
      rc = 1;
      break;
    }
    if (flow == NULL) {
      ls_camera camera;
      memset(&camera, 0, sizeof camera); /* intrinsics 0 = the preset's */
      camera.width = fb.width;
      camera.height = fb.height;
      st = ls_flow_create(preset, &camera, backend, &flow);
      if (st != LS_OK) {
        rc = fail_status(NULL, st, ls_last_error());
        free(fb.pixels);
        break;
      }
    }
    frame.data = fb.pixels;
    frame.width = fb.width;
    frame.height = fb.height;
    frame.stride = (size_t)fb.width * (fb.format == LS_PIXEL_UYVY ? 2u : 1u);
    frame.format = fb.format;
    /* No timestamps here: NaN = 1 / fps of the preset; no gyro; height unknown. */
    st = ls_flow_feed(flow, &frame, NAN, NULL, NAN, &r);
    if (st != LS_OK) {
      rc = fail_status(names[i], st, ls_flow_last_error(flow));
      free(fb.pixels);
      break;
    }
    if (r.has_result) {
      printf("%lu,%d,%d,%d,%d,%.6f,%.6f,%.6f,%.6f,%d\n", (unsigned long)r.frame, r.corners, r.tracked, r.inliers_u,
             r.inliers_v, r.eps_u, r.eps_v, r.eps, r.divergence, r.valid);
    }
    free(last.pixels);
    last = fb;
  }
  ls_flow_destroy(flow);
  free_names(names, count);

  if (rc == 0 && model_path != NULL) {
    ls_model* model = NULL;
    ls_judge_options opt;
    ls_frame_judgement j;
    ls_frame frame;
    st = ls_model_load(model_path, backend, &model);
    if (st != LS_OK) {
      rc = fail_status(NULL, st, ls_last_error());
    } else {
      ls_judge_options_init(&opt);
      opt.grid_rows = grid_rows;
      opt.grid_cols = grid_cols;
      opt.threshold = threshold;
      opt.height_m = height;
      frame.data = last.pixels;
      frame.width = last.width;
      frame.height = last.height;
      frame.stride = (size_t)last.width * (last.format == LS_PIXEL_UYVY ? 2u : 1u);
      frame.format = last.format;
      st = ls_judge(model, &frame, &opt, &j);
      if (st != LS_OK) {
        rc = fail_status(NULL, st, ls_model_last_error(model));
      } else {
        printf("\neps_hat %.6f entropy %.4f patches %d obstacle %s\n", j.whole.eps_hat, j.whole.entropy,
               j.whole.patches, tristate(j.whole.obstacle));
        printf("landing cell row %d col %d (grid %dx%d) eps_hat %.6f safe %s offset %.2f %.2f px", j.landing.row,
               j.landing.col, j.grid_rows, j.grid_cols, j.landing.eps_hat, tristate(j.landing.safe),
               j.landing.offset_x_px, j.landing.offset_y_px);
        if (!isnan(j.landing.move_x_m)) printf(" move %.4f %.4f m", j.landing.move_x_m, j.landing.move_y_m);
        printf("\n");
      }
      ls_model_destroy(model);
    }
  }
  free(last.pixels);
  return rc;
}

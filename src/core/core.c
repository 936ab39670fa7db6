#define _POSIX_C_SOURCE 200809L
#include "core.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int hb_fail(hb_error *err, int code, const char *fmt, ...) {
  if (err) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    err->code = code;
  }
  return code;
}

int hb_error_prefix(hb_error *err, const char *fmt, ...) {
  if (!err) return HB_ERR_VALUE;
  char prefix[512], old[sizeof err->msg];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(prefix, sizeof prefix, fmt, ap);
  va_end(ap);
  memcpy(old, err->msg, sizeof old);
  snprintf(err->msg, sizeof err->msg, "%s: %.1500s", prefix, old);
  return err->code;
}

void *hb_calloc(size_t n, size_t size, hb_error *err) {
  if (n == 0) n = 1;
  if (size && n > (size_t)-1 / size) {
    hb_fail(err, HB_ERR_MEM, "allocation of %zu x %zu bytes overflows", n, size);
    return NULL;
  }
  void *p = calloc(n, size);
  if (!p) hb_fail(err, HB_ERR_MEM, "out of memory allocating %zu bytes", n * size);
  return p;
}

int hb_num_cpus(void) {
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 1 ? (int)n : 1;
}

char *hb_strdup(const char *s, hb_error *err) {
  size_t n = strlen(s) + 1;
  char *p = hb_calloc(n, 1, err);
  if (p) memcpy(p, s, n);
  return p;
}

void *hb_realloc(void *p, size_t n, size_t size, hb_error *err) {
  if (n == 0) n = 1;
  if (size && n > (size_t)-1 / size) {
    hb_fail(err, HB_ERR_MEM, "allocation of %zu x %zu bytes overflows", n, size);
    return NULL;
  }
  void *q = realloc(p, n * size);
  if (!q) hb_fail(err, HB_ERR_MEM, "out of memory allocating %zu bytes", n * size);
  return q;
}

int hb_grow(void **p, hb_int *cap, hb_int need, size_t size, hb_error *err) {
  if (need <= *cap) return HB_OK;
  hb_int c = *cap > 0 ? *cap : 16;
  while (c < need) c *= 2;
  void *q = hb_realloc(*p, (size_t)c, size, err);
  if (!q) return HB_ERR_MEM;
  *p = q;
  *cap = c;
  return HB_OK;
}

int hb_out_open(hb_out *o, const char *path, hb_error *err) {
  memset(o, 0, sizeof *o);
  if (strlen(path) >= sizeof o->path)
    return hb_fail(err, HB_ERR_IO, "%s: path too long", path);
  snprintf(o->path, sizeof o->path, "%s", path);
  snprintf(o->tmp, sizeof o->tmp, "%s.tmp.%ld", path, (long)getpid());
  o->f = fopen(o->tmp, "w");
  if (!o->f) return hb_fail(err, HB_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
  return HB_OK;
}

int hb_out_commit(hb_out *o, hb_error *err) {
  if (!o->f) return hb_fail(err, HB_ERR_IO, "%s: not open", o->path);
  int bad = ferror(o->f);
  if (fclose(o->f) != 0) bad = 1;
  o->f = NULL;
  if (bad) {
    remove(o->tmp);
    return hb_fail(err, HB_ERR_IO, "%s: write failed", o->path);
  }
  if (rename(o->tmp, o->path) != 0) {
    int e = errno;
    remove(o->tmp);
    return hb_fail(err, HB_ERR_IO, "%s: cannot write (moving the finished file into place): %s",
                   o->path, strerror(e));
  }
  return HB_OK;
}

void hb_out_abort(hb_out *o) {
  if (o->f) {
    fclose(o->f);
    o->f = NULL;
    remove(o->tmp);
  }
}

static const char *file_kind(mode_t m) {
  if (S_ISDIR(m)) return "is a directory";
  if (S_ISFIFO(m)) return "is a FIFO (named pipe), not a regular file";
  if (S_ISCHR(m) || S_ISBLK(m)) return "is a device, not a regular file";
  if (S_ISSOCK(m)) return "is a socket, not a regular file";
  return "is not a regular file";
}

int hb_check_regular_file(const char *path, hb_error *err) {
  struct stat st;
  if (!path || !*path) return hb_fail(err, HB_ERR_IO, "an empty file name");
  if (stat(path, &st) != 0) return hb_fail(err, HB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  if (!S_ISREG(st.st_mode)) return hb_fail(err, HB_ERR_IO, "%s: %s", path, file_kind(st.st_mode));
  return HB_OK;
}

int hb_check_name(const char *name, const char *where, hb_error *err) {
  const char *why = NULL;
  if (!*name) why = "is empty";
  else if (strlen(name) > 128) why = "is longer than 128 characters";
  else if (name[0] == '.') why = "starts with '.'";
  else if (strchr(name, '/')) why = "contains '/'";
  for (const char *p = name; !why && *p; p++)
    if ((unsigned char)*p < 0x20 || *p == 0x7f) why = "contains a control character";
  if (!why) return HB_OK;
  return hb_fail(err, HB_ERR_VALUE,
                 "%s: name '%.64s' %s (a name is one file name: no '/', '..', leading '.' or "
                 "control characters)", where, name, why);
}

int hb_mkdir_p(const char *dir, hb_error *err) {
  char buf[4096];
  if (strlen(dir) >= sizeof buf) return hb_fail(err, HB_ERR_IO, "%s: path too long", dir);
  snprintf(buf, sizeof buf, "%s", dir);
  for (char *p = buf + 1; *p; p++) {
    if (*p != '/') continue;
    *p = 0;
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
      return hb_fail(err, HB_ERR_IO, "%s: cannot create directory: %s", buf, strerror(errno));
    *p = '/';
  }
  if (mkdir(buf, 0777) != 0 && errno != EEXIST)
    return hb_fail(err, HB_ERR_IO, "%s: cannot create directory: %s", buf, strerror(errno));
  struct stat st;
  if (stat(buf, &st) != 0 || !S_ISDIR(st.st_mode))
    return hb_fail(err, HB_ERR_IO, "%s: exists and is not a directory", buf);
  return HB_OK;
}

int hb_file_sync(FILE *f, const char *path, hb_error *err) {
  if (fflush(f) != 0 || ferror(f))
    return hb_fail(err, HB_ERR_IO, "%s: write failed: %s", path, strerror(errno));
  if (fsync(fileno(f)) != 0 && errno != EINVAL && errno != EROFS)
    return hb_fail(err, HB_ERR_IO, "%s: fsync failed: %s", path, strerror(errno));
  return HB_OK;
}

/* Opens (creating) and flocks path; a lock whose file was removed or replaced meanwhile (its
 * previous holder releasing) is taken again. HB_OK, or an error; *busy = 1 when another
 * process holds it (without wait). */
static int lock_take(hb_lock *l, const char *path, int wait, int *busy, hb_error *err) {
  *busy = 0;
  for (int attempt = 0; attempt < 1000; attempt++) {
    int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0)
      return hb_fail(err, HB_ERR_IO, "%s: cannot create the lock file: %s", path, strerror(errno));
    int r;
    while ((r = flock(fd, wait ? LOCK_EX : LOCK_EX | LOCK_NB)) != 0 && errno == EINTR) {
    }
    if (r != 0) {
      int e = errno;
      close(fd);
      *busy = e == EWOULDBLOCK;
      return hb_fail(err, HB_ERR_IO, "%s: cannot lock: %s", path, strerror(e));
    }
    struct stat held, now;
    if (fstat(fd, &held) == 0 && stat(path, &now) == 0 && held.st_ino == now.st_ino &&
        held.st_dev == now.st_dev) {
      l->fd = fd;
      snprintf(l->path, sizeof l->path, "%s", path);
      return HB_OK;
    }
    close(fd); /* locked a file its holder has just removed: take the new one */
  }
  return hb_fail(err, HB_ERR_IO, "%s: the lock file keeps being replaced", path);
}

/* hb_out's PATH.tmp.<pid> left in dir (and depth levels below) by a process that was killed
 * while writing: its pid no longer exists. */
static void remove_tmp_files(const char *dir, int depth) {
  DIR *d = opendir(dir);
  if (!d) return;
  struct dirent *e;
  char path[4400];
  while ((e = readdir(d))) {
    if (e->d_name[0] == '.' && (!e->d_name[1] || (e->d_name[1] == '.' && !e->d_name[2]))) continue;
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    const char *t = strstr(e->d_name, ".tmp.");
    struct stat st;
    if (lstat(path, &st) != 0) continue;
    if (S_ISDIR(st.st_mode)) {
      if (depth > 0) remove_tmp_files(path, depth - 1);
    } else if (t && t[5] && strspn(t + 5, "0123456789") == strlen(t + 5)) {
      long pid = strtol(t + 5, NULL, 10); /* a live writer's (another directory's lock) stays */
      if (pid > 0 && kill((pid_t)pid, 0) != 0 && errno == ESRCH) remove(path);
    }
  }
  closedir(d);
}

int hb_lock_dir(hb_lock *l, const char *dir, hb_error *err) {
  *l = HB_LOCK_NONE;
  if (!dir || !dir[0]) return hb_fail(err, HB_ERR_IO, "the output directory is an empty name");
  HB_CALL(hb_mkdir_p(dir, err));
  char path[4200];
  if (snprintf(path, sizeof path, "%s/.lock", dir) >= (int)sizeof path)
    return hb_fail(err, HB_ERR_IO, "%s: path too long", dir);
  if (access(dir, W_OK | X_OK) != 0)
    return hb_fail(err, HB_ERR_IO, "%s: output directory not writable: %s", dir, strerror(errno));
  int busy, r = lock_take(l, path, 0, &busy, err);
  if (r < 0 && busy)
    return hb_fail(err, HB_ERR_IO,
                   "%s: another hotbox is writing this output directory (it holds %s); "
                   "wait for it to end or choose another --out",
                   dir, path);
  HB_CALL(r);
  remove_tmp_files(dir, 1);
  return HB_OK;
}

int hb_lock_wait(hb_lock *l, const char *path, hb_error *err) {
  *l = HB_LOCK_NONE;
  int busy;
  return lock_take(l, path, 1, &busy, err);
}

void hb_lock_release(hb_lock *l) {
  if (l->fd >= 0) {
    if (l->path[0]) unlink(l->path); /* while still held: see hb_lock_dir */
    close(l->fd);                    /* closing the descriptor drops the flock */
  }
  l->fd = -1;
  l->path[0] = 0;
}

uint64_t hb_fnv1a(uint64_t h, const void *data, size_t n) {
  const unsigned char *b = data;
  for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * 0x100000001b3ULL;
  return h;
}

int hb_fnv1a_file(uint64_t *h, const char *path, hb_error *err) {
  HB_CALL(hb_check_regular_file(path, err));
  FILE *f = fopen(path, "rb");
  if (!f) return hb_fail(err, HB_ERR_IO, "%s: cannot read", path);
  unsigned char buf[65536];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) *h = hb_fnv1a(*h, buf, n);
  int bad = ferror(f);
  fclose(f);
  return bad ? hb_fail(err, HB_ERR_IO, "%s: read failed", path) : HB_OK;
}

double hb_time_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

long hb_peak_rss_bytes(void) {
  struct rusage ru;
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
  return ru.ru_maxrss * 1024L;
}

void hb_run_pair(void *(*fn)(void *), void *a, void *b) {
  pthread_t th;
  int threaded = pthread_create(&th, NULL, fn, b) == 0;
  fn(a);
  if (threaded)
    pthread_join(th, NULL);
  else
    fn(b);
}

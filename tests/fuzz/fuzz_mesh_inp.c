/* libFuzzer target for the .inp reader (src/mesh/read_inp.c): the input bytes become m.inp in
 * a private temporary directory and are imported with default options; a success must pass
 * mesh_check, a failure must leave the mesh NULL with a message. Build and run:
 * tests/fuzz/README.md. */
#include "mesh/mesh.h"

#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char path[256];

static void cleanup(void) {
  unlink(path);
  char *slash = strrchr(path, '/');
  if (slash) {
    *slash = 0;
    rmdir(path);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (!path[0]) {
    char dir[] = "/tmp/hotbox_fuzz_inp.XXXXXX";
    if (!mkdtemp(dir)) abort();
    snprintf(path, sizeof path, "%s/m.inp", dir);
    atexit(cleanup);
  }
  int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) abort();
  size_t done = 0;
  while (done < size) {
    ssize_t w = write(fd, data + done, size - done);
    if (w <= 0) abort();
    done += (size_t)w;
  }
  close(fd);
  hb_error err = {0};
  mesh *m = NULL;
  int rc = mesh_import(path, NULL, &m, &err);
  if (rc < 0 && (m != NULL || err.msg[0] == 0)) abort();
  if (rc == HB_OK && mesh_check(m, &err) < 0) abort();
  mesh_destroy(&m);
  return 0;
}

/* How concealed a planted effect is (diag_concealment_of): validate_concealment WITHOUT.csv
 * WITH.csv, two recordings of the same seed without and with the effect. Prints one line:
 * "concealed <0|1> sensor <id> peak_k <x> spread_k <x> type_gap_k <x> touched <n>". Used by
 * tests/bench/diagnose_proof.sh. */
#include <stdio.h>

#include "diagnose/diagnose.h"

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: validate_concealment WITHOUT.csv WITH.csv\n");
    return 2;
  }
  hb_error err = {0};
  fleet_rec *a = NULL, *b = NULL;
  diag_concealment c;
  int rc = fleet_rec_read(argv[1], NULL, &a, &err);
  if (rc == HB_OK) rc = fleet_rec_read(argv[2], NULL, &b, &err);
  if (rc == HB_OK) rc = diag_concealment_of(a, b, &c, &err);
  if (rc == HB_OK)
    printf("concealed %d sensor %s peak_k %.3f spread_k %.3f type_gap_k %.3f touched %d\n",
           c.concealed, c.sensor >= 0 ? fleet_rec_sensor(a, c.sensor)->id : "-", c.peak_k,
           c.spread_k, c.type_gap_k, c.touched);
  else
    fprintf(stderr, "validate_concealment: %s\n", err.msg);
  fleet_rec_destroy(&a);
  fleet_rec_destroy(&b);
  return rc == HB_OK ? 0 : 1;
}

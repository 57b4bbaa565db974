/* The two hybrid callbacks a test model without time events or assertions still has to give
 * (hlc_data_new rejects a hybrid model without them). */
#ifndef NO_TIME_EVENTS_H
#define NO_TIME_EVENTS_H
#include "hlc_rt.h"

static int next_time_event(hlc_data *d, hlc_real t) {
  (void)d; (void)t;
  return 0;
}

static int check(hlc_data *d, hlc_real t) {
  (void)d; (void)t;
  return 0;
}
#endif

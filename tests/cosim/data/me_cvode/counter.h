/* A counter of time events that asks to end the run (tests/cosim/test_me_terminate.py):
 *
 *   x' = 1                 (one continuous state, x(0) = 0: the time)
 *   n  = time events so far, one every `period` s from t = period
 *
 * At the first time event at or after stop_at, with mode 0, n is counted and the event
 * iteration sets terminateSimulation (with a log message); with mode 1, the first
 * CompletedIntegratorStep at or after stop_at sets terminateSimulation instead. */
#define MODEL_NAME "counter"
#define NX 1
#define NZ 0
enum { TIME, X, DER_X, N, PERIOD, STOP_AT, MODE, NVARS };
static const int STATE_VR[NX] = {X};
static const int DER_VR[NX] = {DER_X};
static int settable(int vr) { return vr == PERIOD || vr == STOP_AT || vr == MODE || vr == X; }

static void model_init(Model *m) { m->r[PERIOD] = 0.1; m->r[STOP_AT] = 0.45; }
static void model_compute(Model *m) { m->r[DER_X] = 1.0; }
static int model_event(Model *m, int *changed, int *terminate, double *next) {
    double *r = m->r, due = (r[N] + 1.0) * r[PERIOD];
    if (r[TIME] >= due - 1e-9 * r[PERIOD]) {
        r[N] += 1.0;
        if (r[MODE] == 0.0 && r[TIME] >= r[STOP_AT]) {
            *terminate = 1;
            LOG(m, "counter: stop_at reached");
        }
    }
    *next = (r[N] + 1.0) * r[PERIOD];
    return 1;
}
static int model_step(Model *m, int *terminate) {
    if (m->r[MODE] == 1.0 && m->r[TIME] >= m->r[STOP_AT] - 1e-12) *terminate = 1;
    return 0;
}

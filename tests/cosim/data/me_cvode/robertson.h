/* The Robertson problem (a stiff chemical kinetics ODE, Hairer & Wanner II, IV.1):
 *
 *   y1' = -k1 y1 + k3 y2 y3
 *   y2' =  k1 y1 - k3 y2 y3 - k2 y2^2
 *   y3' =  k2 y2^2
 *
 * k1 = 0.04, k2 = 3e7, k3 = 1e4 (1/s), y(0) = (1, 0, 0); y1 + y2 + y3 = 1 for all t.
 * Event indicator z = y1 - y1_mark: its event counts `marks` (the states unchanged), to
 * test CVode's root finding. FMI 3 only: the structural parameter `dae` (Boolean), the
 * FMI-LS-DAE manifest's EnableDAEParameter (this model has no DAE form: true is refused). */
#define MODEL_NAME "robertson"
#define NX 3
#define NZ 1
enum { TIME, Y1, Y2, Y3, DER_Y1, DER_Y2, DER_Y3, K1, K2, K3, Z, Y1_MARK, MARKS, NVARS };
static const int STATE_VR[NX] = {Y1, Y2, Y3};
static const int DER_VR[NX] = {DER_Y1, DER_Y2, DER_Y3};
static int settable(int vr) { return vr == K1 || vr == K2 || vr == K3 || vr == Y1_MARK ||
                                     vr == Y1 || vr == Y2 || vr == Y3; }

static void model_init(Model *m) {
    m->r[Y1] = 1.0; m->r[K1] = 0.04; m->r[K2] = 3e7; m->r[K3] = 1e4; m->r[Y1_MARK] = 0.9;
}
static void model_compute(Model *m) {
    double *r = m->r;
    r[DER_Y1] = -r[K1] * r[Y1] + r[K3] * r[Y2] * r[Y3];
    r[DER_Y2] = r[K1] * r[Y1] - r[K3] * r[Y2] * r[Y3] - r[K2] * r[Y2] * r[Y2];
    r[DER_Y3] = r[K2] * r[Y2] * r[Y2];
    m->z[0] = r[Y1] - r[Y1_MARK];
}
/* the event iteration: 1 if a next event time is defined (*next) */
static int model_event(Model *m, int *changed, int *terminate, double *next) {
    if (m->z[0] <= 0.0 && !m->marked) { m->marked = 1; m->r[MARKS] += 1.0; }
    return 0;
}
static int model_step(Model *m, int *terminate) { return 0; }

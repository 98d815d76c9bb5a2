/*
 * model_runtime.c -- FMI-version-independent part of the FMU runtime:
 * instances, variable access with state checks, fixed-step RK4 stepping,
 * FMU state snapshots and their serialization, logging.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

/* ---- instances ------------------------------------------------------------ */

static void *default_alloc(size_t n, size_t size) { return calloc(n, size); }
static void default_dealloc(void *p) { free(p); }

ModelInstance *mi_create(const char *instance_name, int fmi_version, InterfaceType type,
                         int logging_on, ModelLogFunction log_fn, void *env,
                         void *(*alloc)(size_t, size_t), void (*dealloc)(void *)) {
    ModelInstance *m;
    size_t len;

    if (!alloc || !dealloc) {
        alloc = default_alloc;
        dealloc = default_dealloc;
    }
    m = (ModelInstance *)alloc(1, sizeof(ModelInstance));
    if (!m) return NULL;
    memset(m, 0, sizeof(ModelInstance));
    m->alloc = alloc;
    m->dealloc = dealloc;
    m->fmi_version = fmi_version;
    m->interface_type = type;
    m->logging_on = logging_on ? 1 : 0;
    m->log_events = m->logging_on;
    m->log_fn = log_fn;
    m->env = env;

    len = strlen(instance_name ? instance_name : "") + 1;
    m->instance_name = (char *)alloc(len, 1);
    if (!m->instance_name) {
        dealloc(m);
        return NULL;
    }
    memcpy(m->instance_name, instance_name ? instance_name : "", len);
    mi_reset(m);
    return m;
}

void mi_free(ModelInstance *m) {
    if (!m) return;
    m->dealloc(m->instance_name);
    m->dealloc(m);
}

void mi_reset(ModelInstance *m) {
    size_t k;
    for (k = 0; k < MODEL_N_VARIABLES; k++) {
        const ModelVariable *v = &model_variables[k];
        if (v->type == VT_FLOAT64) {
            m->f[v->slot] = v->initial == INIT_CALCULATED ? 0.0 : v->start;
        } else {
            m->i[v->slot] = (int32_t)v->start;
        }
    }
    m->time = 0.0;
    m->state = ST_INSTANTIATED;
    m->outputs_valid = 0;
}

/* ---- logging -------------------------------------------------------------- */

void mi_log(ModelInstance *m, ModelStatus status, const char *fmt, ...) {
    char message[1024];
    const char *category;
    va_list args;

    if (!m || !m->log_fn) return;
    if (status == MS_OK) {
        if (!(m->logging_on && m->log_events)) return;
        category = "logEvents";
    } else {
        category = status <= MS_DISCARD ? "logStatusWarning" : "logStatusError";
    }
    va_start(args, fmt);
    vsnprintf(message, sizeof(message), fmt, args);
    va_end(args);
    m->log_fn(m, status, category, message);
}

const char *mi_state_name(const ModelInstance *m) {
    switch (m->state) {
    case ST_INSTANTIATED: return "Instantiated";
    case ST_INITIALIZATION: return "Initialization Mode";
    case ST_STEP: return m->fmi_version == 2 ? "Step Complete (co-simulation)" : "Step Mode";
    case ST_EVENT: return "Event Mode";
    case ST_CONTINUOUS: return "Continuous-Time Mode";
    case ST_TERMINATED: return "Terminated";
    case ST_ERROR: return "Error (after a call returned an error)";
    }
    return "unknown";
}

int mi_invalid_state(ModelInstance *m, const char *function, int allowed) {
    if ((int)m->state & allowed) return 0;
    mi_log(m, MS_ERROR, "%s: illegal call in state %s", function, mi_state_name(m));
    return 1;
}

/* ---- variable access ------------------------------------------------------ */

static const char *causality_name(Causality c) {
    switch (c) {
    case CAUS_PARAMETER: return "parameter";
    case CAUS_INPUT: return "input";
    case CAUS_OUTPUT: return "output";
    case CAUS_LOCAL: return "local";
    }
    return "?";
}

static const char *variability_name(Variability v) {
    switch (v) {
    case VAR_CONSTANT: return "constant";
    case VAR_FIXED: return "fixed";
    case VAR_TUNABLE: return "tunable";
    case VAR_DISCRETE: return "discrete";
    case VAR_CONTINUOUS: return "continuous";
    }
    return "?";
}

const ModelVariable *mi_find_variable(uint32_t vr) {
    size_t k;
    for (k = 0; k < MODEL_N_VARIABLES; k++) {
        if (model_variables[k].vr == vr) return &model_variables[k];
    }
    return NULL;
}

/* May the variable be set in the current state? */
static int settable(const ModelInstance *m, const ModelVariable *v) {
    if (v->variability == VAR_CONSTANT) return 0;
    switch (m->state) {
    case ST_INSTANTIATED:
        return v->causality == CAUS_INPUT || v->initial != INIT_CALCULATED;
    case ST_INITIALIZATION:
        return v->causality == CAUS_INPUT || v->initial == INIT_EXACT;
    case ST_STEP:
    case ST_EVENT:
        return v->causality == CAUS_INPUT ||
               (v->causality == CAUS_PARAMETER && v->variability == VAR_TUNABLE);
    case ST_CONTINUOUS:
        return v->causality == CAUS_INPUT && v->variability == VAR_CONTINUOUS;
    default:
        return 0;
    }
}

static const ModelVariable *lookup(ModelInstance *m, const char *fn, uint32_t vr, VarType type) {
    const ModelVariable *v = mi_find_variable(vr);
    if (!v) {
        mi_log(m, MS_ERROR, "%s: unknown value reference %u", fn, (unsigned)vr);
        return NULL;
    }
    if (v->type != type) {
        mi_log(m, MS_ERROR, "%s: variable \"%s\" (value reference %u) is of type %s", fn, v->name,
               (unsigned)vr, v->type == VT_FLOAT64 ? "Float64/Real" : "Int32/Integer");
        return NULL;
    }
    return v;
}

static ModelStatus check_set(ModelInstance *m, const char *fn, const ModelVariable *v,
                             double value) {
    if (!settable(m, v)) {
        mi_log(m, MS_ERROR,
               "%s: variable \"%s\" (value reference %u, causality %s, variability %s%s) "
               "cannot be set in state %s",
               fn, v->name, (unsigned)v->vr, causality_name(v->causality),
               variability_name(v->variability),
               v->initial == INIT_CALCULATED ? ", initial calculated" : "", mi_state_name(m));
        return MS_ERROR;
    }
    if (!isfinite(value)) {
        mi_log(m, MS_ERROR, "%s: value %g for variable \"%s\" is not finite", fn, value, v->name);
        return MS_ERROR;
    }
    if (value < v->min || value > v->max) {
        mi_log(m, MS_ERROR, "%s: value %g for variable \"%s\" is outside [%g, %g]", fn, value,
               v->name, v->min, v->max);
        return MS_ERROR;
    }
    return MS_OK;
}

static int needs_outputs(const ModelVariable *v) {
    return v->initial == INIT_CALCULATED;
}

ModelStatus mi_update_outputs(ModelInstance *m) {
    ModelStatus status;
    if (m->outputs_valid) return MS_OK;
    status = model_outputs(m);
    if (status <= MS_WARNING) m->outputs_valid = 1;
    return status;
}

ModelStatus mi_get_float64(ModelInstance *m, const char *fn, const uint32_t vr[], size_t nvr,
                           double values[]) {
    size_t k;
    ModelStatus status = MS_OK;
    int outputs_done = 0;

    if (nvr > 0 && (!vr || !values)) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn);
        return MS_ERROR;
    }
    for (k = 0; k < nvr; k++) {
        const ModelVariable *v;
        if (m->fmi_version == 3 && vr[k] == MODEL_VR_TIME) {
            values[k] = m->time;
            continue;
        }
        v = lookup(m, fn, vr[k], VT_FLOAT64);
        if (!v) return MS_ERROR;
        if (needs_outputs(v) && !outputs_done) {
            ModelStatus s = mi_update_outputs(m);
            outputs_done = 1;
            if (s > status) status = s;
        }
        values[k] = m->f[v->slot];
    }
    return status;
}

ModelStatus mi_set_float64(ModelInstance *m, const char *fn, const uint32_t vr[], size_t nvr,
                           const double values[]) {
    size_t k;
    if (nvr > 0 && (!vr || !values)) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn);
        return MS_ERROR;
    }
    /* check everything first so that a failing call changes nothing */
    for (k = 0; k < nvr; k++) {
        const ModelVariable *v;
        if (m->fmi_version == 3 && vr[k] == MODEL_VR_TIME) {
            mi_log(m, MS_ERROR, "%s: the independent variable \"time\" cannot be set", fn);
            return MS_ERROR;
        }
        v = lookup(m, fn, vr[k], VT_FLOAT64);
        if (!v) return MS_ERROR;
        if (check_set(m, fn, v, values[k]) != MS_OK) return MS_ERROR;
    }
    for (k = 0; k < nvr; k++) {
        const ModelVariable *v = mi_find_variable(vr[k]);
        m->f[v->slot] = values[k];
    }
    if (nvr > 0) m->outputs_valid = 0;
    return MS_OK;
}

ModelStatus mi_get_int32(ModelInstance *m, const char *fn, const uint32_t vr[], size_t nvr,
                         int32_t values[]) {
    size_t k;
    if (nvr > 0 && (!vr || !values)) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn);
        return MS_ERROR;
    }
    for (k = 0; k < nvr; k++) {
        const ModelVariable *v = lookup(m, fn, vr[k], VT_INT32);
        if (!v) return MS_ERROR;
        values[k] = m->i[v->slot];
    }
    return MS_OK;
}

ModelStatus mi_set_int32(ModelInstance *m, const char *fn, const uint32_t vr[], size_t nvr,
                         const int32_t values[]) {
    size_t k;
    if (nvr > 0 && (!vr || !values)) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn);
        return MS_ERROR;
    }
    for (k = 0; k < nvr; k++) {
        const ModelVariable *v = lookup(m, fn, vr[k], VT_INT32);
        if (!v) return MS_ERROR;
        if (check_set(m, fn, v, (double)values[k]) != MS_OK) return MS_ERROR;
    }
    for (k = 0; k < nvr; k++) {
        const ModelVariable *v = mi_find_variable(vr[k]);
        m->i[v->slot] = values[k];
    }
    if (nvr > 0) m->outputs_valid = 0;
    return MS_OK;
}

ModelStatus mi_no_such_type(ModelInstance *m, const char *fn, const uint32_t vr[], size_t nvr) {
    if (nvr == 0) return MS_OK;
    if (m->fmi_version == 3 && vr && vr[0] == MODEL_VR_TIME) {
        mi_log(m, MS_ERROR, "%s: variable \"time\" (value reference %u) is of type Float64", fn,
               (unsigned)vr[0]);
        return MS_ERROR;
    }
    if (vr && mi_find_variable(vr[0])) {
        const ModelVariable *v = mi_find_variable(vr[0]);
        mi_log(m, MS_ERROR, "%s: variable \"%s\" (value reference %u) is of type %s", fn, v->name,
               (unsigned)v->vr, v->type == VT_FLOAT64 ? "Float64/Real" : "Int32/Integer");
    } else {
        mi_log(m, MS_ERROR, "%s: unknown value reference %u", fn, vr ? (unsigned)vr[0] : 0u);
    }
    return MS_ERROR;
}

ModelStatus mi_exit_initialization(ModelInstance *m) {
    ModelStatus status = model_check_parameters(m);
    if (status > MS_WARNING) return status;
    m->outputs_valid = 0;
    return mi_update_outputs(m);
}

/* ---- stepping ------------------------------------------------------------- */

static const char *state_name_of(int k) {
    const int slot = model_state_slots[k];
    size_t j;
    for (j = 0; j < MODEL_N_VARIABLES; j++) {
        if (model_variables[j].type == VT_FLOAT64 && model_variables[j].slot == slot)
            return model_variables[j].name;
    }
    return "?";
}

int mi_invalid_step(ModelInstance *m, const char *fn, double h) {
    if (h > 0.0 && isfinite(h)) return 0;
    mi_log(m, MS_ERROR, "%s: communication step size must be > 0 and finite, got %g", fn, h);
    return 1;
}

ModelStatus mi_do_step(ModelInstance *m, const char *fn, double current_time, double h) {
    double x[MODEL_N_STATES], xt[MODEL_N_STATES];
    double k1[MODEL_N_STATES], k2[MODEL_N_STATES], k3[MODEL_N_STATES], k4[MODEL_N_STATES];
    double dt;
    int n, s, i;
    ModelStatus status = MS_OK, st;

    n = model_substeps(m);
    if (n < 1) {
        mi_log(m, MS_ERROR, "%s: number of substeps must be >= 1, got %d", fn, n);
        return MS_ERROR;
    }
    dt = h / (double)n;

    for (i = 0; i < MODEL_N_STATES; i++) x[i] = m->f[model_state_slots[i]];

    for (s = 0; s < n; s++) {
        st = model_derivatives(m, x, k1);
        if (st > MS_WARNING) return st;
        if (st > status) status = st;
        for (i = 0; i < MODEL_N_STATES; i++) xt[i] = x[i] + 0.5 * dt * k1[i];

        st = model_derivatives(m, xt, k2);
        if (st > MS_WARNING) return st;
        if (st > status) status = st;
        for (i = 0; i < MODEL_N_STATES; i++) xt[i] = x[i] + 0.5 * dt * k2[i];

        st = model_derivatives(m, xt, k3);
        if (st > MS_WARNING) return st;
        if (st > status) status = st;
        for (i = 0; i < MODEL_N_STATES; i++) xt[i] = x[i] + dt * k3[i];

        st = model_derivatives(m, xt, k4);
        if (st > MS_WARNING) return st;
        if (st > status) status = st;
        for (i = 0; i < MODEL_N_STATES; i++)
            x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);

        for (i = 0; i < MODEL_N_STATES; i++) {
            if (!isfinite(x[i])) {
                mi_log(m, MS_ERROR, "%s: state %s became non-finite (%g) in the step from t = %g",
                       fn, state_name_of(i), x[i], current_time);
                return MS_ERROR;
            }
        }
    }

    /* commit only after the whole step succeeded */
    for (i = 0; i < MODEL_N_STATES; i++) m->f[model_state_slots[i]] = x[i];
    m->time = current_time + h;
    m->outputs_valid = 0;
    return status;
}

/* ---- model exchange ------------------------------------------------------- */

static int check_nx(ModelInstance *m, const char *fn, const void *p, size_t nx) {
    if (nx != MODEL_N_STATES) {
        mi_log(m, MS_ERROR, "%s: expected %d continuous states, got %u", fn, MODEL_N_STATES,
               (unsigned)nx);
        return 1;
    }
    if (!p) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn);
        return 1;
    }
    return 0;
}

ModelStatus mi_get_states(ModelInstance *m, const char *fn, double x[], size_t nx) {
    int i;
    if (check_nx(m, fn, x, nx)) return MS_ERROR;
    for (i = 0; i < MODEL_N_STATES; i++) x[i] = m->f[model_state_slots[i]];
    return MS_OK;
}

ModelStatus mi_set_states(ModelInstance *m, const char *fn, const double x[], size_t nx) {
    int i;
    if (check_nx(m, fn, x, nx)) return MS_ERROR;
    for (i = 0; i < MODEL_N_STATES; i++) m->f[model_state_slots[i]] = x[i];
    m->outputs_valid = 0;
    return MS_OK;
}

ModelStatus mi_get_derivatives(ModelInstance *m, const char *fn, double dx[], size_t nx) {
    double x[MODEL_N_STATES];
    int i;
    if (check_nx(m, fn, dx, nx)) return MS_ERROR;
    for (i = 0; i < MODEL_N_STATES; i++) x[i] = m->f[model_state_slots[i]];
    return model_derivatives(m, x, dx);
}

ModelStatus mi_get_nominals(ModelInstance *m, const char *fn, double nominals[], size_t nx) {
    int i;
    if (check_nx(m, fn, nominals, nx)) return MS_ERROR;
    for (i = 0; i < MODEL_N_STATES; i++) nominals[i] = 1.0;
    return MS_OK;
}

/* ---- FMU state snapshots and serialization -------------------------------- */

#define SNAPSHOT_MAGIC 0x54435354u /* "TCST" */
#define SERIAL_MAGIC "TCOSIMST"
#define SERIAL_FORMAT 1u
#define SERIAL_TOKEN_LEN 64

typedef struct {
    uint32_t magic;
    int32_t state;
    int32_t outputs_valid;
    double time;
    double f[MODEL_N_FLOAT64];
    int32_t i[MODEL_N_INT32 > 0 ? MODEL_N_INT32 : 1];
} Snapshot;

void *mi_snapshot_get(ModelInstance *m, void *previous) {
    Snapshot *s = (Snapshot *)previous;
    if (s && s->magic != SNAPSHOT_MAGIC) {
        mi_log(m, MS_ERROR, "GetFMUState: the given FMU state was not created by this FMU");
        return NULL;
    }
    if (!s) {
        s = (Snapshot *)m->alloc(1, sizeof(Snapshot));
        if (!s) {
            mi_log(m, MS_ERROR, "GetFMUState: out of memory");
            return NULL;
        }
    }
    s->magic = SNAPSHOT_MAGIC;
    s->state = (int32_t)m->state;
    s->outputs_valid = m->outputs_valid;
    s->time = m->time;
    memcpy(s->f, m->f, sizeof(m->f));
    memcpy(s->i, m->i, sizeof(m->i));
    return s;
}

ModelStatus mi_snapshot_set(ModelInstance *m, const void *snapshot) {
    const Snapshot *s = (const Snapshot *)snapshot;
    if (!s || s->magic != SNAPSHOT_MAGIC) {
        mi_log(m, MS_ERROR, "SetFMUState: invalid FMU state (NULL or not created by this FMU)");
        return MS_ERROR;
    }
    m->state = (ModelState)s->state;
    m->outputs_valid = s->outputs_valid;
    m->time = s->time;
    memcpy(m->f, s->f, sizeof(m->f));
    memcpy(m->i, s->i, sizeof(m->i));
    return MS_OK;
}

void mi_snapshot_free(ModelInstance *m, void *snapshot) {
    Snapshot *s = (Snapshot *)snapshot;
    if (!s) return;
    s->magic = 0;
    m->dealloc(s);
}

/* Layout (native byte order):
 *   char[8] "TCOSIMST" | u32 format | u32 nFloat64 | u32 nInt32 | u32 state |
 *   u32 outputs_valid | u32 reserved | f64 time | f64[nFloat64] | i32[nInt32] |
 *   char[64] instantiation token (zero padded) */
#define SERIAL_HEADER (8 + 6 * 4 + 8)

size_t mi_serialized_size(void) {
    return SERIAL_HEADER + MODEL_N_FLOAT64 * sizeof(double) + MODEL_N_INT32 * sizeof(int32_t) +
           SERIAL_TOKEN_LEN;
}

static void put_u32(unsigned char **p, uint32_t v) {
    memcpy(*p, &v, 4);
    *p += 4;
}

static uint32_t get_u32(const unsigned char **p) {
    uint32_t v;
    memcpy(&v, *p, 4);
    *p += 4;
    return v;
}

ModelStatus mi_serialize(ModelInstance *m, const void *snapshot, unsigned char *buffer,
                         size_t size) {
    const Snapshot *s = (const Snapshot *)snapshot;
    unsigned char *p = buffer;
    char token[SERIAL_TOKEN_LEN];

    if (!s || s->magic != SNAPSHOT_MAGIC) {
        mi_log(m, MS_ERROR, "SerializeFMUState: invalid FMU state");
        return MS_ERROR;
    }
    if (!buffer || size < mi_serialized_size()) {
        mi_log(m, MS_ERROR, "SerializeFMUState: buffer of %u bytes is too small (%u needed)",
               (unsigned)size, (unsigned)mi_serialized_size());
        return MS_ERROR;
    }
    memcpy(p, SERIAL_MAGIC, 8);
    p += 8;
    put_u32(&p, SERIAL_FORMAT);
    put_u32(&p, (uint32_t)MODEL_N_FLOAT64);
    put_u32(&p, (uint32_t)MODEL_N_INT32);
    put_u32(&p, (uint32_t)s->state);
    put_u32(&p, (uint32_t)s->outputs_valid);
    put_u32(&p, 0u);
    memcpy(p, &s->time, 8);
    p += 8;
    memcpy(p, s->f, MODEL_N_FLOAT64 * sizeof(double));
    p += MODEL_N_FLOAT64 * sizeof(double);
    memcpy(p, s->i, MODEL_N_INT32 * sizeof(int32_t));
    p += MODEL_N_INT32 * sizeof(int32_t);
    memset(token, 0, sizeof(token));
    strncpy(token, MODEL_INSTANTIATION_TOKEN, sizeof(token) - 1);
    memcpy(p, token, SERIAL_TOKEN_LEN);
    return MS_OK;
}

ModelStatus mi_deserialize(ModelInstance *m, const unsigned char *buffer, size_t size,
                           void **snapshot) {
    const unsigned char *p = buffer;
    char token[SERIAL_TOKEN_LEN];
    Snapshot tmp;
    uint32_t format, nf, ni, state;

    if (!buffer || !snapshot || size != mi_serialized_size()) {
        mi_log(m, MS_ERROR,
               "DeserializeFMUState: serialized FMU state has %u bytes, expected %u",
               (unsigned)size, (unsigned)mi_serialized_size());
        return MS_ERROR;
    }
    if (memcmp(p, SERIAL_MAGIC, 8) != 0) {
        mi_log(m, MS_ERROR, "DeserializeFMUState: not a serialized state of this FMU type");
        return MS_ERROR;
    }
    p += 8;
    format = get_u32(&p);
    nf = get_u32(&p);
    ni = get_u32(&p);
    state = get_u32(&p);
    memset(&tmp, 0, sizeof(tmp));
    tmp.outputs_valid = (int32_t)get_u32(&p);
    (void)get_u32(&p);
    if (format != SERIAL_FORMAT || nf != MODEL_N_FLOAT64 || ni != MODEL_N_INT32) {
        mi_log(m, MS_ERROR, "DeserializeFMUState: incompatible serialized state layout");
        return MS_ERROR;
    }
    if (state == 0 || (state & (state - 1)) != 0 || state > (uint32_t)ST_ERROR) {
        mi_log(m, MS_ERROR, "DeserializeFMUState: invalid model state %u", (unsigned)state);
        return MS_ERROR;
    }
    memcpy(&tmp.time, p, 8);
    p += 8;
    memcpy(tmp.f, p, MODEL_N_FLOAT64 * sizeof(double));
    p += MODEL_N_FLOAT64 * sizeof(double);
    memcpy(tmp.i, p, MODEL_N_INT32 * sizeof(int32_t));
    p += MODEL_N_INT32 * sizeof(int32_t);
    memset(token, 0, sizeof(token));
    strncpy(token, MODEL_INSTANTIATION_TOKEN, sizeof(token) - 1);
    if (memcmp(p, token, SERIAL_TOKEN_LEN) != 0) {
        mi_log(m, MS_ERROR,
               "DeserializeFMUState: the state was serialized by a different FMU "
               "(instantiation token mismatch)");
        return MS_ERROR;
    }
    tmp.magic = SNAPSHOT_MAGIC;
    tmp.state = (int32_t)state;

    if (*snapshot) {
        Snapshot *s = (Snapshot *)*snapshot;
        if (s->magic != SNAPSHOT_MAGIC) {
            mi_log(m, MS_ERROR, "DeserializeFMUState: the given FMU state is invalid");
            return MS_ERROR;
        }
        *s = tmp;
    } else {
        Snapshot *s = (Snapshot *)m->alloc(1, sizeof(Snapshot));
        if (!s) {
            mi_log(m, MS_ERROR, "DeserializeFMUState: out of memory");
            return MS_ERROR;
        }
        *s = tmp;
        *snapshot = s;
    }
    return MS_OK;
}

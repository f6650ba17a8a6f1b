#include "tire.h"

void tire_eval(const struct tire *t, double deflection, double rate, struct tire_forces *f)
{
    f->force = f->elastic = f->d_deflection = f->d_rate = 0.0;
    if (deflection <= 0.0) return;
    double slope, fd = table_eval(&t->curve, deflection, &slope);
    if (fd <= 0.0) return;
    /* Eq. 5: F_t = n_t (1 + C_T delta') f(delta); the ground cannot pull, so a fast enough
     * extension (delta' < -1/C_T) gives zero, not a negative force. */
    double damp = 1.0 + t->damping * rate;
    f->elastic = t->count * fd;
    if (damp <= 0.0) return;
    f->force = t->count * damp * fd;
    f->d_deflection = t->count * damp * slope;
    f->d_rate = t->count * t->damping * fd;
}

double tire_energy(const struct tire *t, double deflection)
{
    if (deflection <= 0.0) return 0.0;
    return t->count * table_integral(&t->curve, deflection);
}

void tire_free(struct tire *t)
{
    if (t) table_free(&t->curve);
}

/* model.c - coefficients of the model rules (the rules are inline in model.h). */
#include "model.h"

#include <math.h>

/* pi to double precision; M_PI is not ISO C. */
static const double PI = 3.14159265358979323846;

void model_coeffs_init(model_coeffs *c, const ripples_params *p)
{
    c->delta = p->delta;
    c->eps = p->eps;
    c->q0 = p->q0;
    c->D = p->D;
    c->c_edge = p->D / 6.0;
    c->c_diag = p->D / 12.0;
    c->tan_r = tan(p->theta_r * (PI / 180.0));
    c->thresh = c->tan_r + p->tau;
    c->sca = p->model == MODEL_SCA;
    c->max_topples = p->max_topples;
    c->fast_tanh = p->tanh_mode == TANH_FAST;
    c->lifo = p->cascade_order == CASCADE_LIFO;
}

/* model.c - coefficients of the model rules (the rules are inline in model.h). */
#include "model.h"

#include <math.h>

/* pi to double precision; M_PI is not ISO C. */
static const double PI = 3.14159265358979323846;

/* The largest lift of reading `flux` over T in [-1, 1], with lift scale
 * `lift`: (1 + eps - T) peaks at T = -1; (1 + T)(1 + eps - T) at T = eps/2,
 * or at T = 1 when eps >= 2. */
static double flux_q_max(int flux, double lift, double eps)
{
    switch (flux) {
    case FLUX_C:
        return lift;
    case FLUX_E: {
        const double T = eps / 2 < 1.0 ? eps / 2 : 1.0;
        return lift * ((1.0 + T) * (1.0 + eps - T));
    }
    default:
        return lift * (2.0 + eps);
    }
}

const char *model_flux_name(int flux)
{
    static const char *const names[] = {"A", "B", "C", "E"};
    return flux >= 0 && flux <= FLUX_E ? names[flux] : "?";
}

void model_coeffs_init(model_coeffs *c, const ripples_params *p)
{
    c->flux = p->flux;
    c->lift = p->flux == FLUX_B ? p->q0 * p->delta : p->q0;
    c->q_max = flux_q_max(p->flux, c->lift, p->eps);
    c->delta = p->delta;
    c->eps = p->eps;
    c->D = p->D;
    c->c_edge = p->D / 6.0;
    c->c_diag = p->D / 12.0;
    c->tan_r = tan(p->theta_r * (PI / 180.0));
    c->thresh = c->tan_r + p->tau;
    c->sca = p->model == MODEL_SCA;
    c->max_topples = p->max_topples;
    c->max_seconds = p->max_iter_seconds;
    c->stop = NULL;
    c->fast_tanh = p->tanh_mode == TANH_FAST;
    c->lifo = p->cascade_order == CASCADE_LIFO;
}

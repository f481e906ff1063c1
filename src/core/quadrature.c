/*
 * quadrature.c — the directions n(theta, phi) (5) of a material point and their weights:
 * the discrete form of the double integrals over [0, pi]^2 with f_theta^0 = 1/pi (19)
 * and a symmetric f_phi^0 (20) (DESIGN.md section 2).
 *
 * theta: n_theta midpoints, weight 1/n_theta. Exact for the trigonometric polynomials
 * of degree < 2 n_theta that appear in A_ijkl (24) while no bond has failed.
 * phi: mu = cos(phi), Gauss-Legendre on [-1, 1], weight omega_b f_phi^0(phi_b). Exact
 * for A_ijkl when n_mu >= 3 (uniform fabric) or n_mu >= 4 (cos 2phi fabric), since the
 * integrands are polynomials in mu of degree 4 (times f, of degree 2).
 * f_phi^0 = c (1 + a cos 2phi) with c = 1/(2 - 2a/3), so that int f sin(phi) dphi =
 * int f dmu = 1; the weights are renormalised to sum exactly 1 whatever n_mu.
 */
#include <gsl/gsl_integration.h>
#include <math.h>
#include <stdlib.h>

#include "avanet/law.h"
#include "law_internal.h"

av_quad *av_quad_new(int n_theta, int n_mu, double fabric_a) {
    if (n_theta < 1 || n_mu < 1 || !(fabs(fabric_a) < 1.0)) return NULL;
    av_quad *q = calloc(1, sizeof *q);
    gsl_integration_glfixed_table *gl = NULL;
    if (!q) return NULL;
    q->n_theta = n_theta;
    q->n_mu = n_mu;
    q->n = n_theta * n_mu;
    q->w = malloc((size_t)q->n * sizeof *q->w);
    q->dir = malloc((size_t)q->n * sizeof *q->dir);
    gl = gsl_integration_glfixed_table_alloc((size_t)n_mu);
    if (!q->w || !q->dir || !gl) goto fail;
    double c = 1.0 / (2.0 - 2.0 * fabric_a / 3.0), sum = 0.0;
    for (int b = 0; b < n_mu; b++) {
        double mu, omega;
        gsl_integration_glfixed_point(-1.0, 1.0, (size_t)b, &mu, &omega, gl);
        double sin_phi = sqrt(fmax(0.0, 1.0 - mu * mu));
        double f = c * (1.0 + fabric_a * (2.0 * mu * mu - 1.0)); /* cos 2phi = 2mu^2 - 1 */
        for (int a = 0; a < n_theta; a++) {
            double theta = (a + 0.5) * AV_PI / n_theta;
            int k = b * n_theta + a;
            q->dir[k][0] = sin_phi * cos(theta);
            q->dir[k][1] = sin_phi * sin(theta);
            q->dir[k][2] = mu;
            q->w[k] = omega * f / n_theta;
            sum += q->w[k];
        }
    }
    for (int k = 0; k < q->n; k++)
        q->w[k] /= sum;
    gsl_integration_glfixed_table_free(gl);
    return q;
fail:
    if (gl) gsl_integration_glfixed_table_free(gl);
    av_quad_free(q);
    return NULL;
}

void av_quad_free(av_quad *q) {
    if (!q) return;
    free(q->w);
    free(q->dir);
    free(q);
}

void av_mandel_matrix(const av_quad *q, const unsigned char *lambda, double m[6][6]) {
    /* Voigt pairs in the order 11, 22, 33, 12, 13, 23; shear rows/columns carry sqrt 2
     * each, so that M is the matrix of A_ijkl on the orthonormal Mandel basis (27). */
    static const int pair[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    const double scale[6] = {1, 1, 1, sqrt(2.0), sqrt(2.0), sqrt(2.0)};
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++)
            m[i][j] = 0.0;
    for (int k = 0; k < q->n; k++) {
        if (lambda && !lambda[k]) continue;
        const double *n = q->dir[k];
        double nn[6];
        for (int i = 0; i < 6; i++)
            nn[i] = scale[i] * n[pair[i][0]] * n[pair[i][1]];
        for (int i = 0; i < 6; i++)
            for (int j = 0; j < 6; j++)
                m[i][j] += q->w[k] * nn[i] * nn[j];
    }
}

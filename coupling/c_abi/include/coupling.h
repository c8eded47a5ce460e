/* coupling.h - C ABI of the jetbed coupling library (libcoupling_c.so), fluid side.
 *
 * Protocol: coupling/PROTOCOL.md (version 1). The fluid side leads:
 *   s = cpl_fluid_connect(...)                  handshake (sends grid and fluid fractions)
 *   per step k:
 *     p = cpl_loan_step(s, k, t_k, dt_f)        write 6n doubles at p: u_g x,y,z, grad p x,y,z
 *     cpl_send_step(s)
 *     cpl_receive(s, &k, &t, &dt, &f)           f: 5n doubles eps_g, beta, beta*u_p x,y,z
 *     ... use f ...; cpl_release(s)
 *   cpl_shutdown(s); cpl_close(s)
 * Cell order: i + nx (j + ny k). SI units: m, s, m/s, Pa/m, kg/(m^3 s), kg/(m^2 s^2).
 *
 * Guarantees: no C++ exception or Rust panic crosses this boundary (failures return NULL or -1
 * and cpl_last_error() says why, naming the peer and last completed step where it applies);
 * no signal handlers are installed; the caller's floating-point environment (trap masks,
 * flags) is saved on entry and restored on return of every call.
 * Link: -lcoupling_c, with the library built from the same Cargo.lock as the DEM side.
 */
#ifndef JETBED_COUPLING_H
#define JETBED_COUPLING_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct CplSession cpl_session;

/* Protocol version spoken by this library. */
uint32_t cpl_protocol_version(void);

/* Text of the last failure on this thread ("" if none); valid until the next call. */
const char *cpl_last_error(void);

/* Connects as the fluid side of run `run` and performs the handshake.
 * origin[3] (m), dx (m), counts[3], fluid_fraction[counts[0]*counts[1]*counts[2]] in [0,1].
 * peer_timeout_s / connect_timeout_s <= 0 select the defaults (3 s, 60 s).
 * Returns NULL on failure. */
cpl_session *cpl_fluid_connect(const char *run, const double *origin, double dx,
                               const uint64_t *counts, const double *fluid_fraction,
                               double peer_timeout_s, double connect_timeout_s);

/* Number of grid cells n. */
uint64_t cpl_n_cells(const cpl_session *s);

/* Loans STEP `step` in shared memory; returns where to write its 6n doubles (all must be
 * written), NULL on failure. t: time of the fields (s); dt_f: the step the fluid will take (s). */
double *cpl_loan_step(cpl_session *s, uint64_t step, double t, double dt_f);

/* Sends the loaned STEP. 0 on success, -1 on failure. */
int cpl_send_step(cpl_session *s);

/* Waits for the DEM side. Returns 1 for STEP (outputs set, *fields valid until cpl_release),
 * 0 for SHUTDOWN, -1 on failure (dead/silent peer, peer error, bad data). Outputs may be NULL. */
int cpl_receive(cpl_session *s, uint64_t *step, double *t, double *dt_f, const double **fields);

/* Releases the message of the last cpl_receive. */
void cpl_release(cpl_session *s);

/* Sends SHUTDOWN and waits for the DEM's answer. 0 or -1. */
int cpl_shutdown(cpl_session *s);

/* Frees the session (NULL ignored). */
void cpl_close(cpl_session *s);

#ifdef __cplusplus
}
#endif

#endif /* JETBED_COUPLING_H */

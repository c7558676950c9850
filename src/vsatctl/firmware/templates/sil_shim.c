/*
 * sil_shim.c - host-only entry points of the software-in-the-loop test (not part of the
 * firmware): run the control core over whole sequences so that Python calls C once per batch.
 */
#include <stddef.h>

#include "vsat_control.h"

/* b0, b1, b2, a1, a2 */
static void biquad_from(const int64_t *f, vsat_biquad_coef_t *c)
{
    c->b0 = (int32_t)f[0];
    c->b1 = (int32_t)f[1];
    c->b2 = (int32_t)f[2];
    c->a1 = (int32_t)f[3];
    c->a2 = (int32_t)f[4];
}

static void ctrl_params_from(const int64_t *f, vsat_ctrl_params_t *p)
{
    p->kind = (uint8_t)f[0];
    p->has_lpf = (uint8_t)f[1];
    p->has_notch = (uint8_t)f[2];
    p->kp = (int32_t)f[3];
    p->kit = (int32_t)f[4];
    p->kd = (int32_t)f[5];
    p->lead_b0 = (int32_t)f[6];
    p->lead_b1 = (int32_t)f[7];
    p->lead_a1 = (int32_t)f[8];
    p->acc_limit_q = f[9];
    biquad_from(f + 10, &p->lpf);
    biquad_from(f + 15, &p->notch);
}

static void beyond_params_from(const int64_t *f, vsat_loop_params_t *p)
{
    p->ff.gain = (int32_t)f[0];
    p->ff.inv_c = (int32_t)f[1];
    p->ff.inv_ca = (int32_t)f[2];
    p->ff.dz_up = (int16_t)f[3];
    p->ff.dz_down = (int16_t)f[4];
    p->aw.mode = (uint8_t)f[5];
    p->aw.limit_q = f[6];
    p->aw.kt_ki = (int32_t)f[7];
    p->ff.has_table = (uint8_t)f[8];
    for (int i = 0; i < VSAT_FF_DZ_N; i++) {
        p->ff.dz_up_tab[i] = (int16_t)f[9 + i];
        p->ff.dz_down_tab[i] = (int16_t)f[9 + VSAT_FF_DZ_N + i];
    }
}

/* traj_flat: vmax, accel, decel, thesis_rule */
static void traj_params_from(const int64_t *f, vsat_traj_params_t *p)
{
    p->vmax = (int32_t)f[0];
    p->accel = (int32_t)f[1];
    p->decel = (int32_t)f[2];
    p->thesis_rule = (uint8_t)f[3];
}

/* scurve_flat: vmax_up, vmax_down, at, gov_lead_x100, gov_step, cap_k */
static void scurve_params_from(const int64_t *f, vsat_scurve_params_t *p)
{
    p->vmax_up = (int32_t)f[0];
    p->vmax_down = (int32_t)f[1];
    p->at = (int32_t)f[2];
    p->gov_lead_x100 = (int32_t)f[3];
    p->gov_step = (int32_t)f[4];
    p->cap_k = (int32_t)f[5];
}

/* shaper_flat: n_taps, then n_taps delays, then n_taps amplitudes (at most
 * VSAT_SHAPER_MAX_TAPS: the generated configuration's) */
static void shaper_params_from(const int64_t *f, vsat_shaper_params_t *p)
{
    uint8_t i;

    p->n_taps = (uint8_t)f[0];
    for (i = 0; i < p->n_taps && i < VSAT_SHAPER_MAX_TAPS; i++) {
        p->delay[i] = (uint16_t)f[1 + i];
        p->amp[i] = (int16_t)f[1 + p->n_taps + i];
    }
}

/* n shaper steps over x_q (q); reset[k] != 0 restarts at rest.  signal == 0: references, from
 * rest at x_q[k] (vsat_shaper_step); else a signed velocity or acceleration, from rest at 0
 * (vsat_shaper_step_signal). */
static void sil_shaper(const int64_t *shaper_flat, const int32_t *x_q, const uint8_t *reset,
                       int32_t *y_q, size_t n, int signal)
{
    vsat_shaper_params_t p;
    vsat_shaper_t s;
    size_t k;

    shaper_params_from(shaper_flat, &p);
    for (k = 0; k < n; k++) {
        if (k == 0 || reset[k]) {
            vsat_shaper_reset(&s, signal ? 0 : x_q[k]);
        }
        y_q[k] = signal ? vsat_shaper_step_signal(&p, &s, x_q[k])
                        : vsat_shaper_step(&p, &s, x_q[k]);
    }
}

/* n shaper steps over references r_q (q) from rest at r_q[0]; reset[k] != 0 restarts at
 * rest at r_q[k]. */
void vsat_sil_shaper(const int64_t *shaper_flat, const int32_t *r_q, const uint8_t *reset,
                     int32_t *y_q, size_t n)
{
    sil_shaper(shaper_flat, r_q, reset, y_q, n, 0);
}

/* The same for a signed velocity or acceleration (vsat_shaper_step_signal), from rest at 0. */
void vsat_sil_shaper_signal(const int64_t *shaper_flat, const int32_t *x_q, const uint8_t *reset,
                            int32_t *y_q, size_t n)
{
    sil_shaper(shaper_flat, x_q, reset, y_q, n, 1);
}

/* n feed-forward steps over reference velocities and accelerations (in q) and readings. */
void vsat_sil_ff(const int64_t *beyond_flat, const int64_t *v_q, const int64_t *a_q,
                 const uint16_t *counts, int64_t *u, size_t n)
{
    vsat_loop_params_t p;
    size_t k;

    beyond_params_from(beyond_flat, &p);
    for (k = 0; k < n; k++) {
        int16_t up, down;

        vsat_ff_deadzones(&p.ff, counts[k], &up, &down);
        u[k] = vsat_ff_step(&p.ff, v_q[k], a_q[k], up, down);
    }
}

/* n anti-windup updates: x(k+1) of each (x, e, u_cmd) with u_sat = sat(u_cmd, u_max). */
void vsat_sil_aw(const int64_t *beyond_flat, int64_t u_max, const int64_t *acc_q,
                 const int64_t *e_q, const int64_t *u_cmd, int64_t *acc_out, size_t n)
{
    vsat_loop_params_t p;
    size_t k;

    beyond_params_from(beyond_flat, &p);
    for (k = 0; k < n; k++) {
        int64_t sat = u_cmd[k] > u_max ? u_max : (u_cmd[k] < -u_max ? -u_max : u_cmd[k]);
        acc_out[k] = vsat_aw_update(&p.aw, acc_q[k], e_q[k], u_cmd[k], sat);
    }
}

/* n controller steps; reset[k] != 0 clears the state before step k.  ties[k] counts the
 * roundings of an exact half in step k. */
void vsat_sil_ctrl(const int64_t *flat, const int32_t *error_q, const uint8_t *reset,
                   int64_t *u, int64_t *inner, uint8_t *ties, size_t n)
{
    vsat_ctrl_params_t p;
    vsat_ctrl_state_t s;
    size_t k;

    ctrl_params_from(flat, &p);
    vsat_ctrl_reset(&s);
    for (k = 0; k < n; k++) {
        uint32_t before = vsat_rounding_ties;
        if (reset[k]) {
            vsat_ctrl_reset(&s);
        }
        u[k] = vsat_ctrl_step(&p, &s, error_q[k]);
        inner[k] = s.inner;
        ties[k] = (uint8_t)(vsat_rounding_ties - before);
    }
}

/* One trapezoid from start to target (counts): the desired positions (q) of each period until
 * the target is reached, at most max_steps; returns how many were written.  ties: decisions
 * taken at an exact equality (in the reset and up to each period). */
size_t vsat_sil_traj(const int64_t *flat, int32_t start, int32_t target, int32_t *position_q,
                     uint8_t *ties, size_t max_steps)
{
    vsat_traj_params_t p;
    vsat_traj_t t;
    size_t k = 0;

    traj_params_from(flat, &p);
    uint32_t before = vsat_rounding_ties;

    vsat_traj_reset(&p, &t, start, target);
    while (k < max_steps && !t.done) {
        position_q[k] = vsat_traj_step(&p, &t);
        ties[k++] = (uint8_t)(vsat_rounding_ties != before);
    }
    return k;
}

/* S-curve sequences: before period k, op[k] = 1 resets at rest at start[k] heading for
 * target[k] (counts), 2 retargets to target[k], 3 stops (the nearest whole count it can stop
 * at), 0 nothing; then one step.  Out: the desired position (q), the velocity and acceleration
 * handed to the feed-forward (q), done. */
void vsat_sil_scurve(const int64_t *flat, const uint8_t *op, const int32_t *start,
                     const int32_t *target, const int32_t *lead_x100, int32_t *out_q,
                     int32_t *v_q, int32_t *a_q, uint8_t *done, size_t n)
{
    vsat_scurve_params_t p;
    static vsat_scurve_t s;
    size_t k;

    scurve_params_from(flat, &p);
    for (k = 0; k < n; k++) {
        if (op[k] == 1) {
            vsat_scurve_reset(&s, start[k], target[k]);
        } else if (op[k] == 2) {
            vsat_scurve_retarget(&s, target[k]);
        } else if (op[k] == 3) {
            vsat_scurve_retarget(&s, vsat_scurve_stop_counts(&p, &s));
        }
        out_q[k] = vsat_scurve_step(&p, &s, lead_x100[k]);
        v_q[k] = s.velocity_q;
        a_q[k] = s.accel_q;
        done[k] = s.done;
    }
}

/* The whole loop over recorded sensor readings, as the control interrupt runs it: a move to
 * target from the first reading, then one vsat_loop_step per period.  loop_flat: has_traj,
 * u_max, limit_lo, limit_hi, stall_periods, then the S-curve's vmax_up, vmax_down, at;
 * beyond_flat: the feed-forward and anti-windup. */
void vsat_sil_loop(const int64_t *ctrl_flat, const int64_t *traj_flat, const int64_t *loop_flat,
                   const int64_t *beyond_flat, const int64_t *shaper_flat, int16_t target,
                   const uint16_t *counts,
                   int16_t *u, uint8_t *ties, size_t n)
{
    vsat_loop_params_t p;
    static vsat_loop_t l;
    size_t k;

    ctrl_params_from(ctrl_flat, &p.ctrl);
    traj_params_from(traj_flat, &p.traj);
    p.has_traj = (uint8_t)loop_flat[0];
    p.u_max = (int16_t)loop_flat[1];
    p.limit_lo = (int16_t)loop_flat[2];
    p.limit_hi = (int16_t)loop_flat[3];
    p.stall_periods = (uint16_t)loop_flat[4];
    scurve_params_from(loop_flat + 5, &p.scurve);
    beyond_params_from(beyond_flat, &p);
    shaper_params_from(shaper_flat, &p.shaper);
    for (k = 0; k < n; k++) {
        uint32_t before = vsat_rounding_ties;
        if (k == 0) {
            (void)vsat_loop_command(&p, &l, target, counts[0]);
        }
        u[k] = vsat_loop_step(&p, &l, counts[k]);
        ties[k] = (uint8_t)(vsat_rounding_ties - before);
    }
}

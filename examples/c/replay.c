/*
 * The C interface of gnc-core from C: run from the repository root with no arguments,
 *
 *   (a) solves the five flat-guidance vectors of tests/data/flat_guidance.csv (a copy of
 *       tests/data/flat_guidance.json) to the tolerances of crates/gnc-core/tests/flat_guidance.rs,
 *       within the documented evaluation bound;
 *   (b) replays tests/data/fsw_log_7.csv, every flight-computer call of run 7 of the paper's
 *       campaign, and tests/data/fsw_log_budget_3.csv, run 3 of seed 1 with the error budget
 *       (format 2: the accelerometer samples, the flight software's error-budget parameters),
 *       and tests/data/fsw_log_site_3.csv, run 3 of seed 1 with configs/pinpoint.toml (format 4:
 *       the landing site, the coast samples and control cycles before ignition, the problem
 *       each phase (a) sample solved, phase (b) holding the site; a log of format 3, without
 *       `a_problem`, replays too), and tests/data/fsw_log_recoast_3.csv, run 3 of seed 1 with the error
 *       budget and configs/pinpoint-errors.toml (a mid-course coast: the phase (a) sample that
 *       cuts the engine, the coast again and the second ignition), and
 *       tests/data/fsw_log_raise_9461.csv, run 9461 of seed 1 with configs/pinpoint.toml (a
 *       raise: the raise ahead's ignition, the vertical burn's samples, the cut at its end, the
 *       coast again and the ignition for the site; every raise sample must be followed by a
 *       sample no later than the raise's end, `ends_in_sample`):
 *       a fresh flight computer built from the parameters the log records is fed the recorded
 *       inputs in order, and every output must equal the recorded one bit for bit (the log's
 *       decimals are shortest round-trip, so strtod gives back the exact doubles).
 *
 *   (c) replays tests/data/fsw_log_site_3.csv again with faults injected: before each of its
 *       calls, the same call with a time the flight computer must refuse (NaN, +-inf, 1e300,
 *       negative, before the last call's), and before the site is set, a site with a NaN angle
 *       and one with an infinite rate; each must be INVALID_ARGUMENT naming its field, and the
 *       recorded calls that follow must still give the recorded outputs bit for bit.
 *
 * Exits 0 only if all of that holds. With arguments, `replay LOG...` replays each log given
 * instead (exit 0 when all are bit for bit); an option is refused with exit 2.
 * Build and run: bash examples/c/build.sh.
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gnc_core.h"

#define FLAT_CSV "tests/data/flat_guidance.csv"
#define FSW_LOG "tests/data/fsw_log_7.csv"
#define FSW_LOG_BUDGET "tests/data/fsw_log_budget_3.csv"
#define FSW_LOG_SITE "tests/data/fsw_log_site_3.csv"
#define FSW_LOG_RECOAST "tests/data/fsw_log_recoast_3.csv"
#define FSW_LOG_RAISE "tests/data/fsw_log_raise_9461.csv"
#define MAX_LINE 4096
#define MAX_CELLS 64

static int failures = 0;

static void fail(const char *what, long line, const char *detail) {
    if (failures < 20) {
        fprintf(stderr, "replay: %s", what);
        if (line > 0) {
            fprintf(stderr, " (line %ld)", line);
        }
        fprintf(stderr, ": %s\n", detail);
    }
    failures++;
}

/* Splits a line in place at commas (the files have no quoted cells); strips the newline. */
static size_t split(char *line, char **cells, size_t max) {
    size_t n = 0;
    line[strcspn(line, "\r\n")] = '\0';
    char *p = line;
    while (n < max) {
        cells[n++] = p;
        char *comma = strchr(p, ',');
        if (comma == NULL) {
            break;
        }
        *comma = '\0';
        p = comma + 1;
    }
    return n;
}

/* The whole cell as a double (strtod: correctly rounded, so the log's decimals are exact). */
static int parse_f64(const char *s, double *out) {
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    return *s != '\0' && *end == '\0' && errno != ERANGE;
}

static int parse_i64(const char *s, long long *out) {
    char *end;
    errno = 0;
    *out = strtoll(s, &end, 10);
    return *s != '\0' && *end == '\0' && errno == 0;
}

static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

/* ---- (a) the five flat-guidance vectors ---- */

static int flat_vectors(void) {
    FILE *f = fopen(FLAT_CSV, "r");
    if (f == NULL) {
        fail("cannot open " FLAT_CSV, 0, strerror(errno));
        return 0;
    }
    uint64_t bound = 0;
    if (gnc_flat_max_evaluations(NULL, &bound) != GNC_STATUS_OK) {
        fail("gnc_flat_max_evaluations", 0, gnc_last_error_message());
    }
    char line[MAX_LINE];
    char *c[MAX_CELLS];
    long n = 0, ok = 0;
    double worst_t_go = 0.0;
    uint32_t worst_evaluations = 0;
    if (fgets(line, sizeof line, f) == NULL) {
        fail(FLAT_CSV, 1, "empty file");
    }
    while (fgets(line, sizeof line, f) != NULL) {
        long lineno = n + 2;
        if (split(line, c, MAX_CELLS) != 12) {
            fail(FLAT_CSV, lineno, "not 12 cells");
            continue;
        }
        double v[11];
        int parsed = 1;
        for (int i = 0; i < 11; i++) {
            parsed &= parse_f64(c[i + 1], &v[i]);
        }
        if (!parsed) {
            fail(FLAT_CSV, lineno, "a cell is not a number");
            continue;
        }
        n++;
        GncFlatProblem p = {v[0], v[1], v[2], v[3], v[4], v[5], v[6]};
        double l1 = v[7], l3 = v[8], t_go = v[9];
        GncFlatSolution s;
        GncStatus st = gnc_flat_solve(&p, NULL, NULL, &s);
        if (st != GNC_STATUS_OK) {
            fail(c[0], lineno, gnc_last_error_message());
            continue;
        }
        /* crates/gnc-core/tests/flat_guidance.rs: assert_matches and vectors_from_paper_guess. */
        double rel_t_go = fabs(s.t_go / t_go - 1.0);
        GncFlatGuess at = {s.lambda1, s.lambda3, s.t_go};
        double r[3];
        int residuals_ok = gnc_flat_residuals(&p, &at, r) == GNC_STATUS_OK;
        double targets = fmax(fabs(r[0]), fmax(fabs(r[1]), fabs(r[2])));
        int good = rel_t_go <= 1e-9 && fabs(s.lambda1 - l1) <= 1e-8 * fabs(l1) + 1e-15 &&
                   fabs(s.lambda3 - l3) <= 1e-8 * fabs(l3) + 1e-12 && s.residual <= 1e-9 &&
                   residuals_ok && targets <= 1e-8 && s.iterations <= 10 && s.evaluations >= 1 &&
                   s.evaluations <= bound;
        printf("  %-22s t_go %.9f s (rel. err. %.1e), %u iterations, %u evaluations%s\n", c[0],
               s.t_go, rel_t_go, s.iterations, s.evaluations, good ? "" : "  FAILED");
        if (good) {
            ok++;
        } else {
            fail(c[0], lineno, "outside the tolerances of flat_guidance.rs");
        }
        worst_t_go = fmax(worst_t_go, rel_t_go);
        worst_evaluations = s.evaluations > worst_evaluations ? s.evaluations : worst_evaluations;
    }
    fclose(f);
    if (n != 5) {
        fail(FLAT_CSV, 0, "expected 5 cases");
    }
    printf("flat guidance: %ld/%ld vectors within tolerance (t_go rel. err. <= %.1e, at most %u "
           "evaluations, bound %llu)\n",
           ok, n, worst_t_go, worst_evaluations, (unsigned long long)bound);
    return ok == 5 && n == 5;
}

/* ---- (b) the flight-software log ---- */

enum kind { F64, U32, FLAG, LAW };

#define PARAM(section, field, kind) {#section "." #field, offsetof(GncParams, section.field), kind, 0, 0}
#define FLAT(field, kind) {"phase_a.flat." #field, offsetof(GncParams, phase_a.flat.field), kind, 0, 0}
/* A parameter a log holds only when it differs from its default (format 2's). */
#define OPTIONAL(section, field, kind) {#section "." #field, offsetof(GncParams, section.field), kind, 0, 1}
#define KNOWLEDGE(field, kind) \
    {"phase_b.knowledge." #field, offsetof(GncParams, phase_b.knowledge.field), kind, 0, 1}

/* Every parameter of the log (lander_sim::fsw_log::PARAMS), at its place in GncParams. */
static struct param {
    const char *name;
    size_t offset;
    enum kind kind;
    int seen;
    int optional;
} params[] = {
    PARAM(phase_a, hover_altitude, F64),
    PARAM(phase_a, dt, F64),
    PARAM(phase_a, guidance, LAW),
    FLAT(theta0_guess_deg, F64),
    FLAT(thetaf_guess_deg, F64),
    FLAT(tolerance, F64),
    FLAT(max_iterations, U32),
    PARAM(phase_b, dt, F64),
    PARAM(phase_b, v_r_threshold, F64),
    PARAM(phase_b, r11_attitude, F64),
    PARAM(phase_b, r11_vertical, F64),
    PARAM(phase_b, v_t_rel_tolerance, F64),
    PARAM(phase_b, rate_gate_deg_s, F64),
    PARAM(phase_b, surface_relative_eta, FLAG),
    PARAM(phase_b, pad_lever, F64),
    PARAM(phase_b, v_r_guard, F64),
    PARAM(phase_b, terminal_jet_horizon, F64),
    PARAM(control, damping, F64),
    PARAM(control, natural_frequency, F64),
    PARAM(control, gamma, F64),
    PARAM(control, inertia_estimate_factor, F64),
    PARAM(control, inertia_rate_estimate, F64),
    PARAM(control, freeze_adaptation_when_saturated, FLAG),
    PARAM(pwm, duty_cycle, F64),
    PARAM(pwm, min_on_time, F64),
    PARAM(vehicle, thrust, F64),
    PARAM(vehicle, main_exhaust_velocity, F64),
    PARAM(vehicle, inertia_zz, F64),
    PARAM(vehicle, diameter, F64),
    PARAM(vehicle, cm_height, F64),
    PARAM(vehicle, jet_thrust, F64),
    PARAM(vehicle, jet_blowdown_time, F64),
    PARAM(moon, mu, F64),
    PARAM(moon, radius, F64),
    PARAM(moon, rotation_rate, F64),
    OPTIONAL(phase_b, ignition_delay, F64),
    OPTIONAL(phase_b, shutdown_delay, F64),
    KNOWLEDGE(sigmas, F64),
    KNOWLEDGE(altitude, F64),
    KNOWLEDGE(altitude_rel, F64),
    KNOWLEDGE(velocity, F64),
    KNOWLEDGE(velocity_rel, F64),
    KNOWLEDGE(delay, F64),
    KNOWLEDGE(min_window, F64),
    KNOWLEDGE(final_coast, FLAG),
    OPTIONAL(thrust_estimation, time_constant, F64),
    OPTIONAL(delay_estimation, enabled, FLAG),
    OPTIONAL(delay_estimation, prior_weight, F64),
    OPTIONAL(control, inertia_estimate_min, F64),
    OPTIONAL(control, inertia_estimate_max, F64),
    OPTIONAL(vehicle, mass, F64),
};
#define N_PARAMS (sizeof params / sizeof params[0])

/* Every landing-site parameter of a log of format 3 (lander_sim::fsw_log::SITE_PARAMS), at its
   place in GncSiteTarget. */
#define SITE(name, field) {name, offsetof(GncSiteTarget, field), 0}
static struct site_param {
    const char *name;
    size_t offset;
    int seen;
} site_params[] = {
    SITE("site.xi_0", site_xi_0),
    SITE("site.rate", site_rate),
    SITE("horizon", horizon),
    SITE("hold.time_constant_s", hold_time_constant_s),
    SITE("hold.max_speed_m_s", hold_max_speed_m_s),
    SITE("hold.taper_altitude_m", hold_taper_altitude_m),
    SITE("hold.touchdown_altitude_m", hold_touchdown_altitude_m),
    SITE("hold.capture_radius_m", hold_capture_radius_m),
    SITE("hold.hover_altitude_m", hold_hover_altitude_m),
    SITE("hold.hover_speed_m_s", hold_hover_speed_m_s),
    SITE("hold.hover_braking_m_s2", hold_hover_braking_m_s2),
    SITE("hold.hover_range_m", hold_hover_range_m),
    SITE("hold.hover_release_m", hold_hover_release_m),
    SITE("hold.hover_limit_s", hold_hover_limit_s),
    SITE("along_track.fix_noise_m", along_track_fix_noise_m),
    SITE("along_track.velocity_noise_m_s", along_track_velocity_noise_m_s),
    SITE("along_track.initial_error_m", along_track_initial_error_m),
    SITE("ignition.margin_m", ignition_margin_m),
    SITE("ignition.floor_altitude_m", ignition_floor_altitude_m),
    SITE("ignition.max_coast_s", ignition_max_coast_s),
    SITE("ignition.coast_rate_m_s", ignition_coast_rate_m_s),
    SITE("ignition.max_beyond_m", ignition_max_beyond_m),
    SITE("ignition.max_short_m", ignition_max_short_m),
    SITE("ignition.recoast.check_s", recoast_check_s),
    SITE("ignition.recoast.threshold_m", recoast_threshold_m),
    SITE("ignition.recoast.margin_m", recoast_margin_m),
    SITE("ignition.recoast.max_short_m", recoast_max_short_m),
    SITE("ignition.raise_burn.max_s", raise_burn_max_s),
    SITE("ignition.raise_burn.end_v_r_m_s", raise_burn_end_v_r_m_s),
};
#define N_SITE_PARAMS (sizeof site_params / sizeof site_params[0])

static int set_site_param(GncSiteTarget *s, const char *name, const char *value) {
    for (size_t i = 0; i < N_SITE_PARAMS; i++) {
        double x;
        if (strcmp(site_params[i].name, name) != 0 || !parse_f64(value, &x)) {
            continue;
        }
        memcpy((char *)s + site_params[i].offset, &x, sizeof x);
        site_params[i].seen = 1;
        return 1;
    }
    return 0;
}

static int set_param(GncParams *p, const char *name, const char *value) {
    for (size_t i = 0; i < N_PARAMS; i++) {
        if (strcmp(params[i].name, name) != 0) {
            continue;
        }
        char *at = (char *)p + params[i].offset;
        long long n;
        double x;
        switch (params[i].kind) {
        case F64:
            if (!parse_f64(value, &x)) {
                return 0;
            }
            memcpy(at, &x, sizeof x);
            break;
        case U32:
            if (!parse_i64(value, &n) || n < 0 || n > UINT32_MAX) {
                return 0;
            }
            *(uint32_t *)at = (uint32_t)n;
            break;
        case FLAG:
            if (strcmp(value, "true") != 0 && strcmp(value, "false") != 0) {
                return 0;
            }
            *(uint8_t *)at = strcmp(value, "true") == 0;
            break;
        case LAW:
            if (strcmp(value, "flat") != 0) {
                return 0;
            }
            *(uint32_t *)at = GNC_GUIDANCE_LAW_FLAT;
            break;
        }
        params[i].seen = 1;
        return 1;
    }
    return 0;
}

/* Column indices of the log, found by name in its header. */
static struct {
    int kind, t, r, xi, v_r, v_t, psi, psi_dot, mass, phase_b, status;
    int a_sample, a_t_k, a_xi_k, a_t_go, a_lambda1, a_lambda3, a_iterations, a_evaluations, a_residual;
    int b_engine_on, b_main_rule, b_jets, b_attitude_fraction, b_direction, b_jet_rule, b_v_e1,
        b_v_ef, b_r11, b_eta_m;
    int c_psi_c, c_psi_c_dot, c_psi_c_ddot, c_torque, c_on_time, c_sign;
    int specific_force; /* formats 2, 3 and 4, else -1 */
    int i_decision, i_reason, i_time, i_excess; /* formats 3 and 4, else -1 */
    int a_problem;                              /* format 4 only, else -1 */
} col;

/* The log being replayed. */
static const char *log_path;

static int find_columns(char **cells, size_t n) {
    struct {
        const char *name;
        int *index;
    } want[] = {
#define COL(name) {#name, &col.name}
        COL(kind), COL(t), COL(r), COL(xi), COL(v_r), COL(v_t), COL(psi), COL(psi_dot), COL(mass),
        COL(phase_b), COL(status), COL(a_sample), COL(a_t_k), COL(a_xi_k), COL(a_t_go),
        COL(a_lambda1), COL(a_lambda3), COL(a_iterations), COL(a_evaluations), COL(a_residual),
        COL(b_engine_on), COL(b_main_rule), COL(b_jets), COL(b_attitude_fraction), COL(b_direction),
        COL(b_jet_rule), COL(b_v_e1), COL(b_v_ef), COL(b_r11), COL(b_eta_m), COL(c_psi_c),
        COL(c_psi_c_dot), COL(c_psi_c_ddot), COL(c_torque), COL(c_on_time), COL(c_sign),
#undef COL
    };
    for (size_t w = 0; w < sizeof want / sizeof want[0]; w++) {
        *want[w].index = -1;
        for (size_t i = 0; i < n; i++) {
            if (strcmp(cells[i], want[w].name) == 0) {
                *want[w].index = (int)i;
            }
        }
        if (*want[w].index < 0) {
            fail(log_path, 0, want[w].name);
            return 0;
        }
    }
    struct {
        const char *name;
        int *index;
    } optional[] = {
        {"specific_force", &col.specific_force},
        {"i_decision", &col.i_decision},
        {"i_reason", &col.i_reason},
        {"i_time", &col.i_time},
        {"i_excess", &col.i_excess},
        {"a_problem", &col.a_problem},
    };
    for (size_t w = 0; w < sizeof optional / sizeof optional[0]; w++) {
        *optional[w].index = -1;
        for (size_t i = 0; i < n; i++) {
            if (strcmp(cells[i], optional[w].name) == 0) {
                *optional[w].index = (int)i;
            }
        }
    }
    return 1;
}

/* The comparisons of one line: the current line's cells, and counters. */
static char **row;
static long row_line;
static long compared;

static void same_f64(int column, const char *name, double replayed) {
    double recorded;
    compared++;
    if (!parse_f64(row[column], &recorded) || bits(recorded) != bits(replayed)) {
        char detail[256];
        snprintf(detail, sizeof detail, "%s recorded %s, replayed %.17g", name, row[column], replayed);
        fail("output differs", row_line, detail);
    }
}

static void same_int(int column, const char *name, long long replayed) {
    long long recorded;
    compared++;
    if (!parse_i64(row[column], &recorded) || recorded != replayed) {
        char detail[256];
        snprintf(detail, sizeof detail, "%s recorded %s, replayed %lld", name, row[column], replayed);
        fail("output differs", row_line, detail);
    }
}

static void same_text(int column, const char *name, const char *replayed) {
    compared++;
    if (strcmp(row[column], replayed) != 0) {
        char detail[256];
        snprintf(detail, sizeof detail, "%s recorded %s, replayed %s", name, row[column], replayed);
        fail("output differs", row_line, detail);
    }
}

/* Fault injection (a replay with `inject` set): before each timed call of the log, the same
 * call with a time the flight computer must refuse (NaN, +inf, -inf, 1e300, negative, and
 * before the last call's), each INVALID_ARGUMENT naming `t`; the recorded call that follows must
 * still give the recorded outputs bit for bit: a refused call leaves the flight computer as it
 * was. `refused` counts the refusals. */
static int inject = 0;
static long refused = 0;
static double last_t = -1.0;

enum call_kind { CALL_PHASE_A, CALL_PHASE_B, CALL_CONTROL, CALL_COAST, CALL_COAST_CONTROL };

static void refuse_times(GncFlightComputer *fc, enum call_kind kind, const GncMeasurement *m, uint8_t phase_b) {
    double bad[7] = {NAN, INFINITY, -INFINITY, 1e300, -1.0, last_t - 1e-3, 0.0};
    size_t n = last_t > 0.0 ? 6 : 5;
    for (size_t i = 0; i < n; i++) {
        GncStatus st = GNC_STATUS_OK;
        GncPhaseAOutput a;
        GncPhaseBOutput b;
        GncControlOutput c;
        GncCoastOutput k;
        switch (kind) {
        case CALL_PHASE_A: st = gnc_fc_phase_a_sample(fc, bad[i], m, &a); break;
        case CALL_PHASE_B: st = gnc_fc_phase_b_sample_at(fc, bad[i], m, &b); break;
        case CALL_CONTROL: st = gnc_fc_control_cycle(fc, bad[i], m, phase_b, &c); break;
        case CALL_COAST: st = gnc_fc_coast_sample(fc, bad[i], m, &k); break;
        case CALL_COAST_CONTROL: st = gnc_fc_coast_control_cycle(fc, bad[i], m, &c); break;
        }
        if (st != GNC_STATUS_INVALID_ARGUMENT || strcmp(gnc_last_error_field(), "t") != 0) {
            char detail[128];
            snprintf(detail, sizeof detail, "t = %g: status %s, field `%s`", bad[i], gnc_status_name(st),
                     gnc_last_error_field());
            fail("a bad time was not refused", row_line, detail);
        }
        refused++;
    }
}

/* The samples whose solution is a raise, and the end of the last one: the next phase (a)
 * sample must come no later (the raise's end is a sample of its own). */
static long raise_samples = 0;
static double raise_end = -1.0;

static void replay_phase_a(GncFlightComputer *fc, double t, const GncMeasurement *m) {
    if (raise_end >= 0.0 && t > raise_end) {
        fail("a raise's end is not a phase (a) sample", row_line, "the next sample comes later");
    }
    raise_end = -1.0;
    if (inject) {
        refuse_times(fc, CALL_PHASE_A, m, 0);
    }
    last_t = t;
    GncPhaseAOutput out;
    GncStatus st = gnc_fc_phase_a_sample(fc, t, m, &out);
    same_text(col.status, "status", gnc_status_name(st));
    if (st == GNC_STATUS_OK && out.solved == 2) {
        /* A mid-course coast: the log has no solution. */
        same_text(col.a_sample, "a_sample", "coast");
        return;
    }
    if (st == GNC_STATUS_OK) {
        same_text(col.a_sample, "a_sample", out.solved ? "solved" : "kept");
        same_f64(col.a_t_k, "a_t_k", out.t_k);
        same_f64(col.a_xi_k, "a_xi_k", out.xi_k);
        same_f64(col.a_t_go, "a_t_go", out.t_go);
        if (out.flat) {
            same_f64(col.a_lambda1, "a_lambda1", out.lambda1);
            same_f64(col.a_lambda3, "a_lambda3", out.lambda3);
            same_f64(col.a_residual, "a_residual", out.residual);
        } else {
            /* A site law's solution: the log leaves the flat law's unknowns empty. */
            same_text(col.a_lambda1, "a_lambda1", "");
            same_text(col.a_lambda3, "a_lambda3", "");
            same_text(col.a_residual, "a_residual", "");
        }
    }
    if (st == GNC_STATUS_OK || st == GNC_STATUS_NO_CONVERGENCE) {
        same_int(col.a_iterations, "a_iterations", out.iterations);
        same_int(col.a_evaluations, "a_evaluations", out.evaluations);
    }
    if (col.a_problem >= 0) {
        static const char *problems[] = {"free_range", "site", "raise"};
        same_text(col.a_problem, "a_problem", st == GNC_STATUS_OK && out.problem <= 2 ? problems[out.problem] : "");
    }
    if (st == GNC_STATUS_OK && out.ends_in_sample) {
        raise_samples++;
        raise_end = out.t_k + out.t_go;
    }
}

static void replay_phase_b(GncFlightComputer *fc, double t, const GncMeasurement *m) {
    if (inject) {
        refuse_times(fc, CALL_PHASE_B, m, 0);
    }
    last_t = t;
    GncPhaseBOutput out;
    GncStatus st = gnc_fc_phase_b_sample_at(fc, t, m, &out);
    same_text(col.status, "status", gnc_status_name(st));
    if (st != GNC_STATUS_OK) {
        return;
    }
    same_int(col.b_engine_on, "b_engine_on", out.main_engine_on);
    same_text(col.b_main_rule, "b_main_rule", gnc_main_rule_name(out.main_rule));
    same_text(col.b_jets, "b_jets", gnc_jets_name(out.jets));
    same_f64(col.b_attitude_fraction, "b_attitude_fraction", out.attitude_fraction);
    same_f64(col.b_direction, "b_direction", out.direction);
    same_text(col.b_jet_rule, "b_jet_rule", gnc_jet_rule_name(out.jet_rule));
    same_f64(col.b_v_e1, "b_v_e1", out.v_e1);
    same_f64(col.b_v_ef, "b_v_ef", out.v_ef);
    same_f64(col.b_r11, "b_r11", out.r11);
    same_f64(col.b_eta_m, "b_eta_m", out.eta_m);
}

static void replay_coast(GncFlightComputer *fc, double t, const GncMeasurement *m) {
    if (inject) {
        refuse_times(fc, CALL_COAST, m, 0);
    }
    last_t = t;
    GncCoastOutput out;
    GncStatus st = gnc_fc_coast_sample(fc, t, m, &out);
    same_text(col.status, "status", gnc_status_name(st));
    if (st != GNC_STATUS_OK) {
        return;
    }
    same_text(col.i_decision, "i_decision", gnc_ignition_decision_name(out.decision));
    if (out.decision == GNC_IGNITION_DECISION_IGNITE) {
        same_text(col.i_reason, "i_reason", gnc_ignition_reason_name(out.reason));
        same_f64(col.i_time, "i_time", out.time);
    }
    if (out.decision != GNC_IGNITION_DECISION_COAST) {
        same_f64(col.i_excess, "i_excess", out.excess_m);
    }
}

static void same_control(GncStatus st, const GncControlOutput *out);

static void replay_control(GncFlightComputer *fc, double t, const GncMeasurement *m, uint8_t phase_b) {
    if (inject) {
        refuse_times(fc, CALL_CONTROL, m, phase_b);
    }
    last_t = t;
    GncControlOutput out;
    same_control(gnc_fc_control_cycle(fc, t, m, phase_b, &out), &out);
}

static void replay_coast_control(GncFlightComputer *fc, double t, const GncMeasurement *m) {
    if (inject) {
        refuse_times(fc, CALL_COAST_CONTROL, m, 0);
    }
    last_t = t;
    GncControlOutput out;
    same_control(gnc_fc_coast_control_cycle(fc, t, m, &out), &out);
}

static void same_control(GncStatus st, const GncControlOutput *out) {
    same_text(col.status, "status", gnc_status_name(st));
    if (st != GNC_STATUS_OK) {
        return;
    }
    same_f64(col.c_psi_c, "c_psi_c", out->psi_c);
    same_f64(col.c_psi_c_dot, "c_psi_c_dot", out->psi_c_dot);
    same_f64(col.c_psi_c_ddot, "c_psi_c_ddot", out->psi_c_ddot);
    same_f64(col.c_torque, "c_torque", out->torque);
    same_f64(col.c_on_time, "c_on_time", out->pulse_on_time);
    same_int(col.c_sign, "c_sign", out->pulse_sign);
}

static int replay_log(const char *path) {
    log_path = path;
    compared = 0;
    last_t = -1.0;
    for (size_t i = 0; i < N_PARAMS; i++) {
        params[i].seen = 0;
    }
    for (size_t i = 0; i < N_SITE_PARAMS; i++) {
        site_params[i].seen = 0;
    }
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fail("cannot open the log", 0, path);
        return 0;
    }
    GncParams p;
    gnc_params_default(&p);
    GncSiteTarget site;
    gnc_site_target_default(&site);
    int has_site = 0;
    char line[MAX_LINE];
    char *cells[MAX_CELLS];
    long lineno = 0;
    size_t n_params = 0;
    GncFlightComputer *fc = NULL;
    long calls[6] = {0, 0, 0, 0, 0, 0};
    int failures_before = failures;
    while (fgets(line, sizeof line, f) != NULL) {
        lineno++;
        if (strncmp(line, "#param,", 7) == 0) {
            size_t n = split(line + 7, cells, MAX_CELLS);
            if (n != 2 || !set_param(&p, cells[0], cells[1])) {
                fail("unknown or unreadable parameter", lineno, cells[0]);
            }
            n_params++;
            continue;
        }
        if (strncmp(line, "#site,", 6) == 0) {
            size_t n = split(line + 6, cells, MAX_CELLS);
            if (n != 2 || !set_site_param(&site, cells[0], cells[1])) {
                fail("unknown or unreadable site parameter", lineno, cells[0]);
            }
            has_site = 1;
            n_params++;
            continue;
        }
        if (line[0] == '#') {
            continue;
        }
        size_t n = split(line, cells, MAX_CELLS);
        if (fc == NULL) {
            /* The header line: every parameter read, then the flight computer. */
            for (size_t i = 0; i < N_PARAMS; i++) {
                if (!params[i].seen && !params[i].optional) {
                    fail("parameter missing from the log", 0, params[i].name);
                }
            }
            if (failures > failures_before || !find_columns(cells, n)) {
                break;
            }
            if (gnc_fc_create(&p, &fc) != GNC_STATUS_OK) {
                fail("gnc_fc_create", lineno, gnc_last_error_message());
                break;
            }
            for (size_t i = 0; has_site && i < N_SITE_PARAMS; i++) {
                if (!site_params[i].seen) {
                    fail("site parameter missing from the log", 0, site_params[i].name);
                }
            }
            if (has_site && inject) {
                /* A site with a non-finite angle or rate is refused, naming it. */
                GncSiteTarget bad = site;
                bad.site_xi_0 = NAN;
                if (gnc_fc_set_site(fc, &bad) != GNC_STATUS_INVALID_ARGUMENT ||
                    strcmp(gnc_last_error_field(), "site.site_xi_0") != 0) {
                    fail("a NaN site_xi_0 was not refused", lineno, gnc_last_error_field());
                }
                bad = site;
                bad.site_rate = INFINITY;
                if (gnc_fc_set_site(fc, &bad) != GNC_STATUS_INVALID_ARGUMENT ||
                    strcmp(gnc_last_error_field(), "site.site_rate") != 0) {
                    fail("an infinite site_rate was not refused", lineno, gnc_last_error_field());
                }
                refused += 2;
            }
            if (has_site && gnc_fc_set_site(fc, &site) != GNC_STATUS_OK) {
                fail("gnc_fc_set_site", lineno, gnc_last_error_message());
                break;
            }
            continue;
        }
        row = cells;
        row_line = lineno;
        GncMeasurement m;
        double t;
        long long phase_b = 0;
        int ok = parse_f64(cells[col.t], &t) && parse_f64(cells[col.r], &m.r) &&
                 parse_f64(cells[col.xi], &m.xi) && parse_f64(cells[col.v_r], &m.v_r) &&
                 parse_f64(cells[col.v_t], &m.v_t) && parse_f64(cells[col.psi], &m.psi) &&
                 parse_f64(cells[col.psi_dot], &m.psi_dot) && parse_f64(cells[col.mass], &m.mass) &&
                 parse_i64(cells[col.phase_b], &phase_b) && (phase_b == 0 || phase_b == 1);
        size_t columns = col.a_problem >= 0    ? 42
                         : col.i_decision >= 0 ? 41
                         : col.specific_force < 0 ? 36
                                                  : 37;
        if (n != columns || !ok) {
            fail(path, lineno, "unreadable inputs");
            continue;
        }
        if (strcmp(cells[col.kind], "phase_a") == 0) {
            replay_phase_a(fc, t, &m);
            calls[0]++;
        } else if (strcmp(cells[col.kind], "phase_b") == 0) {
            replay_phase_b(fc, t, &m);
            calls[1]++;
        } else if (strcmp(cells[col.kind], "control") == 0) {
            replay_control(fc, t, &m, (uint8_t)phase_b);
            calls[2]++;
        } else if (strcmp(cells[col.kind], "accelerometer") == 0 && col.specific_force >= 0) {
            /* No output: the sample moves the estimates, which the later calls' outputs show. */
            double specific_force;
            if (!parse_f64(cells[col.specific_force], &specific_force)) {
                fail(path, lineno, "unreadable specific_force");
                continue;
            }
            GncStatus st = gnc_fc_accelerometer_sample(fc, specific_force, &m);
            same_text(col.status, "status", gnc_status_name(st));
            calls[3]++;
        } else if (strcmp(cells[col.kind], "coast") == 0 && col.i_decision >= 0) {
            replay_coast(fc, t, &m);
            calls[4]++;
        } else if (strcmp(cells[col.kind], "coast_control") == 0 && col.i_decision >= 0) {
            replay_coast_control(fc, t, &m);
            calls[5]++;
        } else {
            fail(path, lineno, "unknown kind");
        }
    }
    fclose(f);
    gnc_fc_destroy(fc);
    long total = calls[0] + calls[1] + calls[2] + calls[3] + calls[4] + calls[5];
    int good = failures == failures_before && total > 0;
    printf("replay %s: %zu parameters, %ld calls (%ld phase_a, %ld phase_b, %ld control, %ld "
           "accelerometer, %ld coast, %ld coast_control), %ld outputs compared bit for bit, %d "
           "differ\n",
           path, n_params, total, calls[0], calls[1], calls[2], calls[3], calls[4], calls[5],
           compared, failures - failures_before);
    return good;
}

static int usage(void) {
    fprintf(stderr,
            "usage: replay              the flat-guidance vectors and the committed logs, the site log\n"
            "                           also with refused calls injected before each of its calls\n"
            "       replay LOG...       each flight-software log given (fsw_log_<I>.csv), bit for bit\n");
    return 2;
}

int main(int argc, char **argv) {
    if (argc > 1) {
        int good = 1;
        for (int i = 1; i < argc; i++) {
            if (argv[i][0] == '-') {
                return usage();
            }
        }
        for (int i = 1; i < argc; i++) {
            good = replay_log(argv[i]) && good;
        }
        if (good && failures == 0) {
            printf("OK\n");
            return 0;
        }
        printf("FAILED (%d failures)\n", failures);
        return 1;
    }
    int flat = flat_vectors();
    int log = replay_log(FSW_LOG);
    int budget = replay_log(FSW_LOG_BUDGET);
    int site = replay_log(FSW_LOG_SITE);
    int recoast = replay_log(FSW_LOG_RECOAST);
    int raise = replay_log(FSW_LOG_RAISE);
    printf("raise: %ld phase (a) samples of a raise, each followed by a sample at its end or earlier\n",
           raise_samples);
    if (raise_samples == 0) {
        fail(FSW_LOG_RAISE, 0, "no phase (a) sample of a raise");
    }
    inject = 1;
    int injected = replay_log(FSW_LOG_SITE);
    inject = 0;
    printf("faults: %ld refused calls injected into the replay of %s, which stayed bit for bit\n", refused,
           FSW_LOG_SITE);
    if (refused == 0) {
        fail(FSW_LOG_SITE, 0, "no refused call injected");
    }
    if (flat && log && budget && site && recoast && raise && injected && failures == 0) {
        printf("OK\n");
        return 0;
    }
    printf("FAILED (%d failures)\n", failures);
    return 1;
}

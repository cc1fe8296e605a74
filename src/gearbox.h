/*
** gearbox.h -- the double-planetary (double-pinion) gearbox of the study:
** its parameters ([gearbox]/paper keys), gear geometry checks, ISO 6336-1
** Method B mesh stiffness, shaft stiffness GJ/L, inertias from geometry,
** damping, the scalings and the clutch engagement schedule (gb_derive). The
** bond graph is not built here: gb_desc.h translates the parameters into a
** transmission description and the one builder (trb_build) builds it.
**
** Members: sun S (input, through the input shaft), inner planets P1, outer
** planets P2, carrier C (one-way clutch to the housing), ring R (output,
** through the output shaft and driveline compliance to the load inertia).
** The clutch joins R and C. The N planet pairs are lumped into one path (N*k
** meshes, N*J planets), as in the study.
**
** State vector (12 states; 13 with a clutch torque lag, 14 with Scheme B):
**   p.J_sun p.J_p1 p.J_p2 p.J_carrier p.J_ring p.J_out [p.J_motor]  momenta
**   q.K_shaft_in q.K_m1 q.K_m2 q.K_m3 q.K_drive    shaft twists (rad), mesh
**                                                  deflections (m)
**   [z.MOTOR.speed_error_integral] [z.CL.torque] z.OWC.ratchet_angle
** The study's 11-state model (physics.md section 6) has the five member
** momenta, three mesh deflections, the OWC angle and two more of {input
** twist, output twist, load momentum, clutch lag}; ours keeps all of input
** twist, output twist and load momentum (12), and adds the lag when tau > 0.
*/
#ifndef SL_GEARBOX_H
#define SL_GEARBOX_H

#include "bg.h"
#include "laws.h"

typedef struct gb_params {
    /* gear data */
    int zs, zp1, zp2, zr, nplanets;
    double module_mm, alpha_deg, face_mm;
    double x_s, x_p1, x_p2, x_r;
    double E_GPa, nu, rho, G_GPa;
    double CM, CR, rack_hfp;          /* ISO 6336 factors; rack dedendum / mn */
    double mesh_zeta;
    double rim_mm, bore_s_mm, bore_p_mm;
    /* inertias, kg*m^2 (0 = from geometry) */
    double J_sun, J_p1, J_p2, J_ring, J_carrier, J_carrier_body, J_out, J_motor;
    /* shafts */
    double in_d_mm, in_L_mm, out_d_mm, out_L_mm;
    double k_driveline;               /* N*m/rad at the gearbox output */
    double in_zeta, out_zeta;
    /* bearing/churning damping, N*m*s/rad */
    double c_bearing, c_planet;
    /* clutch */
    double kf, peak, tau, cap_max, ramp_fraction, hold_margin;
    double friction_factor;   /* actual/designed clutch friction (scales the commanded capacity) */
    /* one-way clutch */
    double ko, co;
    /* input */
    int scheme;                       /* 'A' or 'B' */
    double w_in, t_launch;
    double motor_kp, motor_ki, motor_tmax, b_pre, b_cut;
    /* load at the output, N*m: T0 + c1*w + c2*w|w| */
    double T_load, c1_load, c2_load;
    /* shift */
    double t_shift, d_shift;
    /* scale factors on every damping, stiffness, inertia */
    double s_damp, s_stiff, s_inertia;
} gb_params;

/* ISO 6336-1 Method B single-mesh results. */
typedef struct iso_mesh {
    double zn1, zn2;       /* virtual tooth numbers (zn2 = 0 for an internal gear: infinity) */
    double qp;             /* q' mm*um/N */
    double cth;            /* c'th N/(mm*um) */
    double cp;             /* c' */
    double eps_alpha;      /* transverse contact ratio */
    double cga;            /* c_gamma_alpha */
    double cgb;            /* c_gamma_beta */
    double k_lin;          /* N/m for face width b */
    double aw_mm, alpha_w; /* working centre distance and pressure angle */
    double clearance_mm;   /* internal mesh: ring-tip contact point beyond T1 */
} iso_mesh;

/* c'th and c' per ISO 6336-1 (6.5/6.6) for a mesh of z1 (pinion) and z2
** (wheel; negative for an internal gear), helix beta, shifts x1/x2, normal
** module mn, pressure angle alpha_n, working centre distance aw_mm (0 =
** from the shifts), face width b_mm, factors CM, CR, CB. Returns 0 or -1 with
** e (interference, impossible geometry). */
int iso_mesh_stiffness(int z1, int z2, double x1, double x2, double beta_deg, double mn,
                       double alpha_n_deg, double aw_mm, double b_mm, double CM, double CR,
                       double CB, iso_mesh *out, sl_err *e);
/* CB of ISO 6336-1 for rack dedendum hfP/mn and pressure angle. */
double iso_cb(double hfp_over_mn, double alpha_n_deg);

/* Derived parameters, for reports and checks (SI units). */
typedef struct gb_derived {
    double rb_s, rb_p1, rb_p2, rb_r;  /* base radii, m */
    double a1, a2, a3;                /* centre distances, m */
    double triangle_deg;              /* angle P1-axis-P2 */
    iso_mesh mesh[3];                 /* S-P1, P1-P2, P2-R */
    double k_mesh[3];                 /* lumped (N pairs) N/m, after scaling */
    double c_mesh[3];                 /* N*s/m */
    double k_tors_sun[3];             /* k_lin*rb^2 referred to the first gear, N*m/rad */
    double J_s, J_p1, J_p2, J_c, J_r, J_o, J_m;  /* after scaling, planets lumped (N*J) */
    double m_p1, m_p2;                /* one planet's mass, kg */
    double k_in, k_out, k_in_shaft, k_out_shaft;  /* N*m/rad */
    double c_in, c_out;
    double J_eff_ring;                /* effective inertia on the ring during the inertia phase */
    double T_hold;                    /* clutch kinetic capacity held during the inertia phase */
    double t_lock_design;             /* designed lock-up time */
    double kappa;                     /* d(w_c)/d(w_r) = Zr/(Zr-Zs) */
    double shuffle_hz;                /* closed-form output-shaft mode in high gear */
} gb_derived;

/* Validates the gear data (assembly condition, centre-distance triangle,
** clearances, internal-mesh interference, positivity) and computes derived
** values. Returns 0 or -1 with e naming the key (section.key) at fault. */
int gb_derive(const gb_params *P, gb_derived *D, sl_err *e);

/* Trajectory columns of a study case (rows from gb_model_sample, gb_desc.h). */
enum {
    GB_T, GB_IN, GB_SUN, GB_P1, GB_P2, GB_CAR, GB_RING, GB_OUT, GB_OUT_ACC, GB_T_IN, GB_T_CL,
    GB_T_OWC, GB_SLIP, GB_CAP, GB_T_SHAFT, GB_F1, GB_F2, GB_F3, GB_CL_MODE, GB_OWC_MODE,
    GB_NCOLS
};
extern const char *const GB_COLUMNS[GB_NCOLS];

#endif

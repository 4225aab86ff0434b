/*
 * paper_rip_ref.c - the paper's controller written by hand, as tight as a careful engineer would
 * write it, with the semantics of the generated core (examples/paper-rip-m4.toml on the Cortex-M4F,
 * examples/paper-rip-avr.toml on the ATmega328P; with RIP_REF_TUNED defined, the tuned gains of
 * examples/paper-rip-tuned.toml and examples/paper-rip-avr-tuned-fixed.toml in float32): the same
 * header, state, inputs and outputs, and the same outputs for every input (the bench checks this
 * step for step).
 *
 * Where it is tighter than the generated code:
 *   - the error and the tolerance gate in 16-bit integers (the error of an ADC count against an
 *     integer setpoint is an exact integer), one int-to-float conversion;
 *   - the gate-off path returns early;
 *   - the anti-windup test compares signs instead of multiplying (excess * inc > 0 cannot
 *     underflow here: |inc| >= ki*T for a non-zero integer error, |excess| >= one ulp of 1);
 *   - no min(|u|, 1) before the dead-zone compensation: u is already clamped to [-1, 1].
 */
#if defined(RIP_REF_TUNED) && defined(__AVR__)
/* The tuned gains (examples/paper-rip-avr-tuned-fixed.toml with numeric = "float32"). */
#include "paper_rip_avr_tuned.h"
#define REF(x) paper_rip_avr_tuned_##x
#define ADC_MAX 1023u
#define SETPOINT 512
#define LIMIT 28u
#define KP 0.04f
#define KI_T 0.004f
#define KD_T 0.2f
#define PERIOD PAPER_RIP_AVR_TUNED_MOTOR_PWM_PERIOD
#elif defined(RIP_REF_TUNED)
/* The tuned gains (examples/paper-rip-tuned.toml). */
#include "paper_rip_tuned.h"
#define REF(x) paper_rip_tuned_##x
#define ADC_MAX 4095u
#define SETPOINT 2048
#define LIMIT 114u
#define KP 0.01f
#define KI_T 0.001f
#define KD_T 0.05f
#define PERIOD PAPER_RIP_TUNED_MOTOR_PWM_PERIOD
#elif defined(__AVR__)
#include "paper_rip_avr.h"
#define REF(x) paper_rip_avr_##x
#define ADC_MAX 1023u
#define SETPOINT 512
#define LIMIT 28u
#define KP 4.0f
#define KI_T 0.4f
#define KD_T 3.2e-7f
#define PERIOD PAPER_RIP_AVR_MOTOR_PWM_PERIOD
#else
#include "paper_rip_m4.h"
#define REF(x) paper_rip_m4_##x
#define ADC_MAX 4095u
#define SETPOINT 2048
#define LIMIT 114u
#define KP 1.0f
#define KI_T 0.1f
#define KD_T 8e-8f
#define PERIOD PAPER_RIP_M4_MOTOR_PWM_PERIOD
#endif

void REF(init)(REF(state) *s)
{
    s->gate_tripped = false;
    s->pid_integ = 0.0f;
    s->pid_dprev = 0.0f;
    s->pid_primed = false;
}

void REF(step)(REF(state) *s, const REF(in) *in, REF(out) *out)
{
    const uint16_t raw = in->pot > ADC_MAX ? ADC_MAX : in->pot;
    const int16_t e = (int16_t)(SETPOINT - (int16_t)raw);
    const uint16_t m = (uint16_t)(e < 0 ? -e : e);
    if (!s->gate_tripped) {
        s->gate_tripped = m > LIMIT;
    } else if (m < LIMIT) {
        s->gate_tripped = false;
    }
    const float error = (float)e;
    if (s->gate_tripped) {
        s->pid_integ = 0.0f;
        s->pid_primed = false;
        s->pid_dprev = error;
        out->motor_duty = 0u;
        out->motor_a = false;
        out->motor_b = false;
        return;
    }
    if (!s->pid_primed) {
        s->pid_dprev = error;
        s->pid_primed = true;
    }
    const float inc = KI_T * error;
    const float unsat = KP * error + (s->pid_integ + inc) + KD_T * (error - s->pid_dprev);
    s->pid_dprev = error;
    const float u = unsat < -1.0f ? -1.0f : (unsat > 1.0f ? 1.0f : unsat);
    const float excess = unsat - u;
    if (excess != 0.0f && inc != 0.0f && ((excess > 0.0f) == (inc > 0.0f))) {
        if ((excess < 0.0f ? -excess : excess) < (inc < 0.0f ? -inc : inc)) {
            s->pid_integ = s->pid_integ + (inc - excess);
        }
    } else {
        s->pid_integ = s->pid_integ + inc;
    }
    if (u == 0.0f) {
        out->motor_duty = 0u;
        out->motor_a = false;
        out->motor_b = false;
        return;
    }
    const float mag = u < 0.0f ? -u : u;
    out->motor_duty = (uint16_t)((0.6f + 0.4f * mag) * (float)PERIOD + 0.5f);
    out->motor_a = u > 0.0f;
    out->motor_b = u < 0.0f;
}

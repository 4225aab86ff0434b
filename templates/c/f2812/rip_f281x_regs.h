/*
 * rip_f281x_regs.h - register map of the TMS320F2812 peripherals used by the
 * firmware that rip generates for the eZdsp F2812.
 *
 * Printed by rip {{ version }} from its register table, rip_f281x_regs.toml in
 * rip's templates/c/f2812/: every block, address, register and bit field, with
 * the document each fact comes from. Register and bit-field names are spelled
 * as in TI's DSP281x header files v1.00, TI's own typos included (PIECRTL,
 * TXFFILIL, RXFIFST; each says so), so code written against those headers
 * (AdcRegs.ADCTRL1.bit.ACQ_PS, EvaRegs.T1CON.all, PieVectTable.TINT0, ...) reads
 * the same here. Where TI's v1.00 header and TI's reference guide disagree on a
 * bit position (T1CON/T2CON FREE and SOFT), the guide wins; the comment says so.
 *
 * References (TI literature numbers):
 *   SPRS174  TMS320F281x Data Manual: memory map, peripheral frames
 *   SPRU060  TMS320x281x Analog-to-Digital Converter (ADC) Reference Guide
 *   SPRU065  TMS320x281x Event Manager (EV) Reference Guide
 *   SPRU078  TMS320x281x System Control and Interrupts Reference Guide
 *            (clocking, watchdog, CPU timers, GPIO, PIE, flash registers)
 *   SPRU051  TMS320x281x Serial Communications Interface (SCI) Reference Guide
 *
 * Conventions
 *   - Every register is 16 bits (CpuTimer TIM/PRD are 32-bit pairs). Only the
 *     <stdint.h> types uint16_t and uint32_t are used: the C28x has a 16-bit
 *     char, so there is no uint8_t on the target.
 *   - A register with fields is `union { uint16_t all; struct ... bit; }`.
 *     Bit-fields are listed LSB first. TI's cl2000 and gcc on x86 both
 *     allocate bit-fields from the least significant bit, so one header serves
 *     both. (uint16_t bit-fields are an implementation-defined type that
 *     C99 allows; gcc accepts them silently under -std=c99 -Wpedantic.)
 *   - "rsvdN" members are reserved bits/words: write 0, never rely on them.
 *   - Each structure covers its peripheral frame word for word; the checks at
 *     the end of this file fail the build if a size or offset is wrong.
 *
 * Two modes
 *   Target (default): compile with TI cl2000 (C28x, COFF ABI) in Code Composer
 *     Studio. The register blocks are external objects that rip_f281x_regs.c
 *     places, with #pragma DATA_SECTION, into sections that F2812.cmd puts on
 *     the peripheral frames. `interrupt` is the cl2000 keyword; EALLOW and
 *     friends are single C28x instructions.
 *   Host (-DRIP_HOST): gcc/clang on the build machine. The register blocks are
 *     ordinary zero-initialised objects defined in rip_f281x_regs.c, so the
 *     whole firmware compiles and links, and a test harness can write inputs
 *     (AdcRegs.ADCRESULT0) and read outputs (EvaRegs.CMPR1). `interrupt`
 *     expands to nothing; EALLOW/EDIS/EINT/DINT/ERTM/DRTM/ESTOP0 are no-ops;
 *     PieVectTable holds plain `void (*)(void)` pointers the harness can call.
 *     Nothing changes by itself in host mode: a status bit the firmware polls
 *     (ADCST.INT_SEQ1, SCICTL2.TXRDY, ...) only changes when the harness
 *     writes it. rip_host_hw_reset() zeroes every block again.
 */
#ifndef RIP_F281X_REGS_H
#define RIP_F281X_REGS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ==========================================================================
 * Compiler glue: interrupt keyword, CPU status-bit instructions, IER/IFR
 * ========================================================================== */

#if defined(RIP_HOST)

#define interrupt             /* ISRs are ordinary functions on the host */
#define EALLOW  ((void)0)     /* allow writes to protected registers     */
#define EDIS    ((void)0)     /* protect them again                       */
#define EINT    ((void)0)     /* clear INTM: enable maskable interrupts  */
#define DINT    ((void)0)     /* set INTM: disable maskable interrupts   */
#define ERTM    ((void)0)     /* clear DBGM: enable real-time debug      */
#define DRTM    ((void)0)     /* set DBGM                                 */
#define ESTOP0  ((void)0)     /* emulation stop                           */

/* CPU interrupt enable / flag registers: plain variables on the host. */
extern volatile uint16_t IER;
extern volatile uint16_t IFR;

#else /* target: TI cl2000 */

#if !defined(__TI_COMPILER_VERSION__) && !defined(interrupt)
#error "rip_f281x_regs.h: target mode needs TI cl2000; for a host build define RIP_HOST"
#endif

#if defined(__TI_EABI__)
/* Under EABI (--abi=eabi) C symbols lose their leading underscore (rip_codestart.asm branches
 * to _c_int00), the run-time zero-initialises uninitialised globals, and with them these
 * register blocks unless every section is NOINIT: a 0 written to WDCR resets the chip. */
/* rip's F2812 start-up and linker file are COFF. */
#error "rip_f281x_regs.h: build with the COFF ABI (--abi=coffabi)"
#endif

#if defined(__TI_STRICT_ANSI_MODE__) && __TI_STRICT_ANSI_MODE__
/* --strict_ansi drops the bare keywords; the double-underscore forms remain. */
#define interrupt __interrupt
#define cregister __cregister
#define asm       __asm
#endif

#define EALLOW  asm(" EALLOW")
#define EDIS    asm(" EDIS")
#define EINT    asm(" clrc INTM")
#define DINT    asm(" setc INTM")
#define ERTM    asm(" clrc DBGM")
#define DRTM    asm(" setc DBGM")
#define ESTOP0  asm(" ESTOP0")

/* CPU core registers, accessed by the compiler as control registers. */
extern cregister volatile uint16_t IER;
extern cregister volatile uint16_t IFR;

#endif /* RIP_HOST */

/* IER/IFR masks for the 14 maskable CPU interrupts (INT1..INT14). */
#define M_INT1   0x0001u   /* PIE group 1: ADCINT, TINT0, XINT1/2, PDPINTA/B */
#define M_INT2   0x0002u   /* PIE group 2: EVA compare / timer 1             */
#define M_INT3   0x0004u   /* PIE group 3: EVA timer 2 / capture             */
#define M_INT4   0x0008u
#define M_INT5   0x0010u
#define M_INT6   0x0020u
#define M_INT7   0x0040u
#define M_INT8   0x0080u
#define M_INT9   0x0100u   /* PIE group 9: SCI-A/B, eCAN                     */
#define M_INT10  0x0200u
#define M_INT11  0x0400u
#define M_INT12  0x0800u
#define M_INT13  0x1000u   /* CPU timer 1 / XINT13 (not through the PIE)     */
#define M_INT14  0x2000u   /* CPU timer 2 (not through the PIE)              */

/* PIEACK bit of each PIE group (write 1 to acknowledge the group). */
#define PIEACK_GROUP1   0x0001u
#define PIEACK_GROUP2   0x0002u
#define PIEACK_GROUP3   0x0004u
#define PIEACK_GROUP4   0x0008u
#define PIEACK_GROUP5   0x0010u
#define PIEACK_GROUP6   0x0020u
#define PIEACK_GROUP7   0x0040u
#define PIEACK_GROUP8   0x0080u
#define PIEACK_GROUP9   0x0100u
#define PIEACK_GROUP10  0x0200u
#define PIEACK_GROUP11  0x0400u
#define PIEACK_GROUP12  0x0800u

/* An interrupt service routine as stored in the PIE vector table. On the C28x
 * this is a 22-bit code address held in 32 bits (2 words). */
typedef interrupt void (*PINT)(void);

/* Entries of the PIE vector table (struct PIE_VECT_TABLE). */
#define RIP_PIE_VECTORS 128u
{{ registers }}

/* ==========================================================================
 * The register blocks (placed by rip_f281x_regs.c and F2812.cmd)
 * ========================================================================== */

{{ externs }}


/* ==========================================================================
 * Linker symbols of the `ramfuncs` section (F2812.cmd): code linked to run
 * from L0 SARAM but loaded into flash, copied by the firmware at start-up:
 *     copy words from &RamfuncsLoadStart up to &RamfuncsLoadEnd
 *     to &RamfuncsRunStart.
 * On the host all three name the same one-word array, so that copy moves
 * nothing and the same start-up code compiles and runs.
 * ========================================================================== */

#if defined(RIP_HOST)
extern uint16_t rip_host_ramfuncs[1];
#define RamfuncsLoadStart (rip_host_ramfuncs[0])
#define RamfuncsLoadEnd   (rip_host_ramfuncs[0])
#define RamfuncsRunStart  (rip_host_ramfuncs[0])

/* Zero every register block, IER, IFR and the PIE vector table (all vectors
 * become null pointers). The harness calls this before each run. Note that
 * on hardware some registers do not reset to zero (see the blocks above). */
void rip_host_hw_reset(void);
#else
extern uint16_t RamfuncsLoadStart;
extern uint16_t RamfuncsLoadEnd;
extern uint16_t RamfuncsRunStart;
#endif


/* ==========================================================================
 * Layout checks: a wrong size or offset makes an array of negative size and
 * stops the build (C99 has no _Static_assert). Sizes are counted in 16-bit
 * words, so the checks hold on the host (2 bytes a word) and on the C28x
 * (sizeof(uint16_t) == 1); PIE vectors are counted in PINT entries.
 * ========================================================================== */

#define RIP_F281X_CHECK(name, cond) \
    typedef uint16_t rip_f281x_check_##name[(cond) ? 1 : -1]
#define RIP_F281X_WORDS(n) ((size_t)(n) * sizeof(uint16_t))
#define RIP_F281X_SIZE(type, words) \
    RIP_F281X_CHECK(size_##type, sizeof(struct type) == RIP_F281X_WORDS(words))
#define RIP_F281X_AT(type, member, base, addr) \
    RIP_F281X_CHECK(at_##type##_##member, \
        offsetof(struct type, member) == RIP_F281X_WORDS((addr) - (base)))

{{ checks }}
#ifdef __cplusplus
}
#endif

#endif /* RIP_F281X_REGS_H */

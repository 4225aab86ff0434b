/*
 * rip_f281x_regs.c - the register blocks declared in rip_f281x_regs.h.
 *
 * Target (TI cl2000): each block is an uninitialised object placed by
 *   #pragma DATA_SECTION into a section of its own; F2812.cmd maps each
 *   section onto its peripheral frame, so `AdcRegs` *is* the ADC at 0x7100.
 *   Under the COFF ABI uninitialised globals get no .cinit record, so the
 *   start-up code never writes to the peripherals. (An EABI build would need
 *   these sections marked NOINIT; rip targets COFF, as TI's F281x tools do.)
 *   The file also puts the boot-to-flash entry point, a branch to the C
 *   runtime, into the `codestart` section at 0x3F7FF6 (BEGIN in F2812.cmd);
 *   define RIP_NO_CODESTART if the project supplies its own.
 *
 * Host (-DRIP_HOST): the blocks are plain zero-initialised objects, so a test
 *   harness can write inputs, run the firmware's ISR and read the outputs.
 */
#include "rip_f281x_regs.h"

#if defined(RIP_HOST)

/* ------------------------------------------------------------------------ */
/* Host: ordinary objects standing in for the peripherals.                   */
/* ------------------------------------------------------------------------ */

volatile struct ADC_REGS       AdcRegs;
volatile struct EVA_REGS       EvaRegs;
volatile struct GPIO_MUX_REGS  GpioMuxRegs;
volatile struct GPIO_DATA_REGS GpioDataRegs;
volatile struct SYS_CTRL_REGS  SysCtrlRegs;
volatile struct FLASH_REGS     FlashRegs;
volatile struct CPUTIMER_REGS  CpuTimer0Regs;
volatile struct PIE_CTRL_REGS  PieCtrlRegs;
struct PIE_VECT_TABLE          PieVectTable;
volatile struct SCI_REGS       SciaRegs;

volatile uint16_t IER;
volatile uint16_t IFR;

uint16_t rip_host_ramfuncs[1];

void rip_host_hw_reset(void)
{
    /* Objects with static storage and no initialiser are all-zero (null
     * pointers in the vector table); whole-struct assignment copies them. */
    static const struct ADC_REGS       adc_zero;
    static const struct EVA_REGS       eva_zero;
    static const struct GPIO_MUX_REGS  gpio_mux_zero;
    static const struct GPIO_DATA_REGS gpio_data_zero;
    static const struct SYS_CTRL_REGS  sys_ctrl_zero;
    static const struct FLASH_REGS     flash_zero;
    static const struct CPUTIMER_REGS  cpu_timer_zero;
    static const struct PIE_CTRL_REGS  pie_ctrl_zero;
    static const struct PIE_VECT_TABLE pie_vect_zero;
    static const struct SCI_REGS       sci_zero;

    AdcRegs       = adc_zero;
    EvaRegs       = eva_zero;
    GpioMuxRegs   = gpio_mux_zero;
    GpioDataRegs  = gpio_data_zero;
    SysCtrlRegs   = sys_ctrl_zero;
    FlashRegs     = flash_zero;
    CpuTimer0Regs = cpu_timer_zero;
    PieCtrlRegs   = pie_ctrl_zero;
    PieVectTable  = pie_vect_zero;
    SciaRegs      = sci_zero;
    IER = 0u;
    IFR = 0u;
    rip_host_ramfuncs[0] = 0u;
}

#else /* target: TI cl2000 */

/* ------------------------------------------------------------------------ */
/* Target: one linker section per peripheral frame (see F2812.cmd).          */
/* ------------------------------------------------------------------------ */

#pragma DATA_SECTION(AdcRegs, "AdcRegsFile");
volatile struct ADC_REGS AdcRegs;

#pragma DATA_SECTION(EvaRegs, "EvaRegsFile");
volatile struct EVA_REGS EvaRegs;

#pragma DATA_SECTION(GpioMuxRegs, "GpioMuxRegsFile");
volatile struct GPIO_MUX_REGS GpioMuxRegs;

#pragma DATA_SECTION(GpioDataRegs, "GpioDataRegsFile");
volatile struct GPIO_DATA_REGS GpioDataRegs;

#pragma DATA_SECTION(SysCtrlRegs, "SysCtrlRegsFile");
volatile struct SYS_CTRL_REGS SysCtrlRegs;

#pragma DATA_SECTION(FlashRegs, "FlashRegsFile");
volatile struct FLASH_REGS FlashRegs;

#pragma DATA_SECTION(CpuTimer0Regs, "CpuTimer0RegsFile");
volatile struct CPUTIMER_REGS CpuTimer0Regs;

#pragma DATA_SECTION(PieCtrlRegs, "PieCtrlRegsFile");
volatile struct PIE_CTRL_REGS PieCtrlRegs;

#pragma DATA_SECTION(PieVectTable, "PieVectTableFile");
struct PIE_VECT_TABLE PieVectTable;

#pragma DATA_SECTION(SciaRegs, "SciaRegsFile");
volatile struct SCI_REGS SciaRegs;

/* Boot to flash: the boot ROM jumps to 0x3F7FF6, two words before the CSM
 * password locations. Put a long branch to the C runtime entry there. The
 * watchdog is still running at that point (about 4.4 ms to a reset at the
 * reset clock); c_int00 only has .cinit to copy before main(), which must
 * service or disable the watchdog first thing. COFF ABI: C symbols carry a
 * leading underscore. */
#if defined(__TI_COMPILER_VERSION__) && !defined(RIP_NO_CODESTART)
asm("        .sect \"codestart\"");
asm("        .ref  _c_int00");
asm("        LB    _c_int00");
asm("        .text");
#endif

#endif /* RIP_HOST */

; rip_codestart.asm - boot-to-flash entry of the rip firmware for the TMS320F2812 (TI cl2000,
; COFF ABI). F2812.cmd places the `codestart` section at BEGIN (0x3F7FF6), where the boot ROM
; jumps in boot-to-flash mode (SPRS174, "Boot ROM").
;
; At reset the watchdog runs from OSCCLK / 512 and resets the device about 4.4 ms later
; (SPRU078, "Watchdog Block"). Before the C run-time start-up (_c_int00), which copies .cinit
; and may take longer than that, the watchdog is disabled here, as TI's
; DSP281x_CodeStartBranch.asm does: WDCR (0x7029) = 0x0068, WDDIS = 1 with the WDCHK check
; bits 101. rip_firmware_init() enables it again at the end of start-up when the model
; services it.

        .ref    _c_int00
        .def    code_start

        .sect   "codestart"
code_start:
        LB      rip_wd_disable          ; two words at BEGIN: branch to the code below

        .text
rip_wd_disable:
        SETC    OBJMODE                 ; C28x object mode (the reset state is C27x)
        EALLOW                          ; WDCR is EALLOW protected
        MOVZ    DP, #7029h >> 6         ; data page of WDCR
        MOV     @7029h, #0068h          ; WDDIS = 1, WDCHK = 101
        EDIS
        LB      _c_int00                ; the C run-time: .cinit, then main()

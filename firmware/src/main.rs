//! The firmware: the control loop of `lib.rs` on the Cortex-M4F of QEMU's `mps2-an386`,
//! reporting through semihosting; on the host, the same loop printing the same lines.
//!
//! Output, one line per item: `case PRESET NAME STEPS fnv=HEX q_end=BITS u_max=BITS` (the
//! FNV-1a of the bits of every q and u, so two runs match only if every value does), then on
//! the target `stack_used=BYTES` (painted stack read back over the closed-loop cases, from the
//! top) and per preset `control_stack PRESET BYTES` and `arm_control_stack PRESET BYTES` (the
//! timed workload's own frames, below the stack pointer at its call) and
//! `ticks PRESET N empty=N updates=M` (SysTick at 25 MHz around M controller updates; under
//! `-icount shift=0` one tick is 40 instructions). The host adds `tracking` lines (max |e| over
//! the last second, max |u|) and the f32-against-f64 differences.
#![cfg_attr(target_os = "none", no_std, no_main)]

use rsmc_firmware::arm::{self, ArmController, JOINTS};
use rsmc_firmware::{run_with, Case, Controller, Fnv, Preset, Sample};

/// Control periods per case: 5 s at 1 kHz.
const STEPS: u32 = 5000;
/// Updates timed for the instruction count.
const TIMED: u32 = 2000;
/// Control periods of the 6-joint arm's move: 1.5 s at 1 kHz.
const ARM_STEPS: u32 = 1500;
/// 6-joint updates timed (on the target).
#[cfg_attr(not(target_os = "none"), allow(dead_code))]
const ARM_TIMED: u32 = 500;

fn arm_line(
    model: &rsmc_core::arm::Arm<f32>,
    ctl: &mut ArmController<f32>,
    preset: Preset,
    mut out: impl FnMut(core::fmt::Arguments<'_>),
) {
    let mut h = Fnv::default();
    let mut e_tail = 0.0f32;
    arm::run_arm(model, ctl, ARM_STEPS, |k, q, u| {
        let r = arm::references::<f32>(k as f32 * 1e-3);
        for i in 0..JOINTS {
            h.push(q[i]);
            h.push(u[i]);
            if k >= ARM_STEPS - 300 {
                e_tail = e_tail.max((r[i].r - q[i]).abs());
            }
        }
    });
    out(format_args!(
        "arm {} {} fnv={:08x} e_tail={:08x}",
        preset.name(),
        ARM_STEPS,
        h.0,
        e_tail.to_bits()
    ));
}

fn case_line(
    ctl: &mut Controller<f32>,
    preset: Preset,
    case: Case,
    mut out: impl FnMut(core::fmt::Arguments<'_>),
) {
    let mut h = Fnv::default();
    let mut u_max = 0.0f32;
    let mut q_end = 0.0f32;
    run_with(ctl, case, STEPS, |s: &Sample<f32>| {
        h.push(s.q);
        h.push(s.u);
        u_max = u_max.max(s.u.abs());
        q_end = s.q;
    });
    out(format_args!(
        "case {} {} {} fnv={:08x} q_end={:08x} u_max={:08x}",
        preset.name(),
        case.name(),
        STEPS,
        h.0,
        q_end.to_bits(),
        u_max.to_bits()
    ));
}

#[cfg(not(target_os = "none"))]
fn main() {
    // `workload PRESET N`: only N updates of the timed workload (for callgrind's count);
    // `arm-workload PRESET N` the same for the 6-joint update
    let args: Vec<String> = std::env::args().collect();
    if matches!(
        args.get(1).map(String::as_str),
        Some("workload" | "arm-workload")
    ) {
        let preset = match args.get(2).map(String::as_str) {
            Some("paper") => Preset::Paper,
            Some("robust") => Preset::Robust,
            other => {
                eprintln!("workload: PRESET must be \"paper\" or \"robust\", got {other:?}");
                std::process::exit(2);
            }
        };
        let n = match args.get(3).map(|s| s.parse::<u32>()) {
            None => TIMED,
            Some(Ok(n)) => n,
            Some(Err(_)) => {
                eprintln!("workload: N must be a whole number >= 0, got {:?}", args[3]);
                std::process::exit(2);
            }
        };
        if args[1] == "arm-workload" {
            println!("{}", arm::arm_workload(preset, n));
        } else {
            println!("{}", rsmc_firmware::tick_workload(preset, n));
        }
        return;
    }
    for preset in Preset::ALL {
        let mut ctl = rsmc_firmware::controller::<f32>(preset);
        for case in Case::ALL {
            case_line(&mut ctl, preset, case, |a| println!("{a}"));
        }
    }
    let model = arm::ur5::<f32>().expect("the built-in UR5");
    for preset in Preset::ALL {
        let mut ctl = arm::arm_controller(&model, preset);
        arm_line(&model, &mut ctl, preset, |a| println!("{a}"));
    }
    // what the loops did: max |e| over the last second, max |u|
    let tail = STEPS - 1000;
    for preset in Preset::ALL {
        for case in Case::ALL {
            let (mut e_tail, mut umax) = (0.0f32, 0.0f32);
            rsmc_firmware::run::<f32>(preset, case, STEPS, |s| {
                if s.k >= tail {
                    e_tail = e_tail.max(s.e.abs());
                }
                umax = umax.max(s.u.abs());
            });
            println!(
                "tracking {} {} max_e_last_1s={e_tail:.3e} max_u={umax:.3e}",
                preset.name(),
                case.name()
            );
        }
    }
    // the f32 loop against the same loop in f64: max |Δq|, max |Δu| per case
    for preset in Preset::ALL {
        for case in Case::ALL {
            let mut q64 = Vec::new();
            let mut u64 = Vec::new();
            rsmc_firmware::run::<f64>(preset, case, STEPS, |s| {
                q64.push(s.q);
                u64.push(s.u);
            });
            let (mut dq, mut du, mut umax) = (0.0f64, 0.0f64, 0.0f64);
            rsmc_firmware::run::<f32>(preset, case, STEPS, |s| {
                let k = s.k as usize;
                dq = dq.max((s.q as f64 - q64[k]).abs());
                du = du.max((s.u as f64 - u64[k]).abs());
                umax = umax.max(u64[k].abs());
            });
            println!(
                "f32-vs-f64 {} {} max_dq={dq:.3e} max_du={du:.3e} max_u={umax:.3e}",
                preset.name(),
                case.name()
            );
        }
    }
}

#[cfg(target_os = "none")]
mod target {
    use core::fmt::Write as _;
    use core::panic::PanicInfo;

    use cortex_m::peripheral::syst::SystClkSource;
    use cortex_m_rt::entry;
    use cortex_m_semihosting::{debug, hio};

    use super::*;

    const PAINT: u32 = 0xC0DE_CAFE;

    extern "C" {
        static mut __sheap: u32;
        static _stack_start: u32;
    }

    /// Paints the free stack from the end of the statics up to just below the current frame.
    fn paint_stack() {
        let sp = cortex_m::register::msp::read() as usize;
        // SAFETY: [__sheap, sp − 256) is RAM that nothing uses yet (no heap; the stack is above)
        unsafe {
            let mut p = core::ptr::addr_of_mut!(__sheap) as usize;
            while p + 4 <= sp - 256 {
                core::ptr::write_volatile(p as *mut u32, PAINT);
                p += 4;
            }
        }
    }

    /// Bytes of stack ever used: from the top down to the lowest word no longer painted.
    fn stack_used() -> usize {
        stack_used_below(core::ptr::addr_of!(_stack_start) as usize)
    }

    /// Bytes of stack used below `base` (a stack pointer read before a call): the call's own
    /// frames, not its caller's.
    fn stack_used_below(base: usize) -> usize {
        // SAFETY: reads the RAM painted above
        unsafe {
            let mut p = core::ptr::addr_of_mut!(__sheap) as usize;
            while p < base && core::ptr::read_volatile(p as *const u32) == PAINT {
                p += 4;
            }
            base - p
        }
    }

    #[entry]
    fn main() -> ! {
        paint_stack();
        let mut stdout = hio::hstdout().ok();
        let mut say = |a: core::fmt::Arguments<'_>| {
            if let Some(o) = stdout.as_mut() {
                let _ = o.write_fmt(a);
                let _ = o.write_str("\n");
            }
        };
        // the controller lives in a `static` (cortex-m's singleton: no allocator, taken once);
        // one static serves both presets, overwritten between them as a firmware would on a
        // mode switch
        let Some(ctl) = cortex_m::singleton!(
            : Controller<f32> = rsmc_firmware::controller(Preset::Paper)
        ) else {
            debug::exit(debug::EXIT_FAILURE);
            #[allow(clippy::empty_loop)]
            loop {}
        };
        for preset in Preset::ALL {
            *ctl = rsmc_firmware::controller(preset);
            for case in Case::ALL {
                case_line(ctl, preset, case, &mut say);
            }
        }
        // the 6-joint arm: its controllers in a second static
        let Some(model) = arm::ur5::<f32>() else {
            debug::exit(debug::EXIT_FAILURE);
            #[allow(clippy::empty_loop)]
            loop {}
        };
        let Some(actl) = cortex_m::singleton!(
            : ArmController<f32> = arm::arm_controller(&model, Preset::Paper)
        ) else {
            debug::exit(debug::EXIT_FAILURE);
            #[allow(clippy::empty_loop)]
            loop {}
        };
        for preset in Preset::ALL {
            *actl = arm::arm_controller(&model, preset);
            arm_line(&model, actl, preset, &mut say);
        }
        say(format_args!("stack_used={}", stack_used()));
        let mut p = cortex_m::Peripherals::take();
        for preset in Preset::ALL {
            // the update loop alone: paint again, run it, read back
            paint_stack();
            let sp0 = cortex_m::register::msp::read() as usize;
            let v0 = core::hint::black_box(rsmc_firmware::tick_workload(preset, 100));
            say(format_args!(
                "control_stack {} {} ({:08x})",
                preset.name(),
                stack_used_below(sp0),
                v0.to_bits()
            ));
            // SysTick at the core clock (25 MHz on mps2), free-running from its 24-bit maximum
            if let Some(p) = p.as_mut() {
                p.SYST.set_clock_source(SystClkSource::Core);
                p.SYST.set_reload(0x00FF_FFFF);
                p.SYST.clear_current();
                p.SYST.enable_counter();
                let t0 = cortex_m::peripheral::SYST::get_current();
                let v = rsmc_firmware::tick_workload(preset, TIMED);
                let t1 = cortex_m::peripheral::SYST::get_current();
                let t2 = cortex_m::peripheral::SYST::get_current();
                let empty = rsmc_firmware::tick_workload(preset, 0);
                let t3 = cortex_m::peripheral::SYST::get_current();
                say(format_args!(
                    "ticks {} {} empty={} updates={} checksum={:08x}",
                    preset.name(),
                    t0.wrapping_sub(t1) & 0x00FF_FFFF,
                    t2.wrapping_sub(t3) & 0x00FF_FFFF,
                    TIMED,
                    (v + empty).to_bits()
                ));
            }
        }
        for preset in Preset::ALL {
            paint_stack();
            let sp0 = cortex_m::register::msp::read() as usize;
            let v0 = core::hint::black_box(arm::arm_workload(preset, 20));
            say(format_args!(
                "arm_control_stack {} {} ({:08x})",
                preset.name(),
                stack_used_below(sp0),
                v0.to_bits()
            ));
            if let Some(p) = p.as_mut() {
                p.SYST.clear_current();
                let t0 = cortex_m::peripheral::SYST::get_current();
                let v = arm::arm_workload(preset, ARM_TIMED);
                let t1 = cortex_m::peripheral::SYST::get_current();
                let t2 = cortex_m::peripheral::SYST::get_current();
                let empty = arm::arm_workload(preset, 0);
                let t3 = cortex_m::peripheral::SYST::get_current();
                say(format_args!(
                    "arm_ticks {} {} empty={} updates={} checksum={:08x}",
                    preset.name(),
                    t0.wrapping_sub(t1) & 0x00FF_FFFF,
                    t2.wrapping_sub(t3) & 0x00FF_FFFF,
                    ARM_TIMED,
                    (v + empty).to_bits()
                ));
            }
        }
        debug::exit(debug::EXIT_SUCCESS);
        #[allow(clippy::empty_loop)]
        loop {}
    }

    #[panic_handler]
    fn panic(_: &PanicInfo) -> ! {
        debug::exit(debug::EXIT_FAILURE);
        #[allow(clippy::empty_loop)]
        loop {}
    }
}

//! `rip monitor MODEL (--port DEV [--baud N] | --pil [TARGET] [--scenario NAME]) [--write
//! NAME=VALUE[@T]]... [--duration T] [--csv FILE] [--plot FILE]`: the host end of the rip link
//! (rip_codegen::monitor has the session; docs/link.md the frames).

use crate::cli::MonitorArgs;
use crate::exit::Exit;
use rip_codegen::monitor::{self, Action, Event, Layout, Session};
use rip_codegen::pil::{self, Chip, PilError};
use rip_model::ir::Model;
use rip_model::link::{Frame, Status};
use rip_model::terminal;
use rip_model::units::{Dim, parse_quantity};
use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Runs the command.
pub fn run(args: &MonitorArgs) -> Exit {
    let (checked, model) = match super::load_model(&args.model, &args.overrides, false) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let bytes = checked.source.text.as_bytes();
    for out in [&args.csv, &args.plot].into_iter().flatten() {
        if !args.force && out.exists() {
            return invalid(&format!("{} exists; pass --force to replace it", out.display()));
        }
    }
    match &args.pil {
        Some(target) => pil_mode(args, &model, bytes, target),
        None => port_mode(args, &model, bytes),
    }
}

fn invalid(message: &str) -> Exit {
    eprintln!("error: {}", terminal::safe(message));
    Exit::Invalid
}

/// A `--write NAME=VALUE[@T]`: when (s), which parameter, what value.
fn parse_set(layout: &Layout, text: &str) -> Result<(f64, u8, f32), String> {
    let (assign, at) = match text.rsplit_once('@') {
        Some((a, t)) => {
            let q = parse_quantity(t.trim()).map_err(|e| format!("--write {text:?}: `{t}`: {e}"))?;
            if q.dim != Dim::TIME || q.si.is_nan() || q.si < 0.0 {
                return Err(format!("--write {text:?}: `{t}` is not a time from the start (\"5 s\")"));
            }
            (a, q.si)
        }
        None => (text, 0.0),
    };
    let (name, value) =
        assign.split_once('=').ok_or_else(|| format!("--write {text:?}: expected NAME=VALUE[@T], e.g. pid.kp=2@5s"))?;
    let (param, v) = layout.check_write(name.trim(), value).map_err(|e| format!("--write {text:?}: {e}"))?;
    Ok((at, param, v))
}

/// One event as a line of the log.
fn describe(session: &Session, e: &Event) -> Option<String> {
    let layout = &session.layout;
    let param = |i: u8| layout.params.get(usize::from(i)).map_or(format!("parameter {i}"), |p| p.name.clone());
    let unit = |i: u8| layout.params.get(usize::from(i)).map_or(String::new(), |p| format!(" {}", p.unit));
    Some(match e {
        Event::Hello { matches: true, .. } => format!("hello: the firmware of `{}`", layout.model),
        Event::Hello { matches: false, frame } => {
            format!("hello from another firmware ({frame:?}): rebuild it from this model, or monitor its own")
        }
        Event::Telemetry { .. } => return None,
        Event::Ack { param: p, status: Status::Accepted, value, seq } if session.wrote(*seq) => {
            format!("{} = {value}{}: acknowledged", param(*p), unit(*p))
        }
        Event::Ack { param: p, status: Status::Accepted, value, .. } => {
            format!("{} is {value}{}", param(*p), unit(*p))
        }
        Event::Ack { param: p, status, value, .. } => {
            format!("{}: {status}; it stays {value}{}", param(*p), unit(*p))
        }
        Event::Nak { seq, reason } => format!("the firmware refused frame {seq}: {reason}"),
        Event::Malformed(err) => format!("dropped bytes from the firmware: {err}"),
    })
}

/// ▁▂▃▄▅▆▇█ of `values`, at most `width` wide (the last ones).
fn sparkline(values: &[f32], width: usize) -> String {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let v = &values[values.len().saturating_sub(width)..];
    let (lo, hi) = v.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
    v.iter()
        .map(|&x| if hi > lo { BARS[(((x - lo) / (hi - lo)) * 7.0).round().clamp(0.0, 7.0) as usize] } else { BARS[0] })
        .collect()
}

/// The summary after a run: per signal its last value, range and sparkline; what went wrong.
fn summary(session: &Session) -> (String, bool) {
    let samples = session.samples();
    let mut s = format!("{} telemetry frames", samples.len());
    if let Some(last) = samples.last() {
        s += &format!(" up to t = {:.2} s", last.0);
    }
    s.push('\n');
    for (i, sig) in session.layout.signals.iter().enumerate() {
        let v: Vec<f32> = samples.iter().map(|x| x.2[i]).collect();
        if let (Some(last), Some(lo), Some(hi)) =
            (v.last(), v.iter().copied().reduce(f32::min), v.iter().copied().reduce(f32::max))
        {
            s += &format!("  {:<10} {:>10} {}  [{lo}, {hi}]  {}\n", sig.name, last, sig.unit, sparkline(&v, 60));
        }
    }
    let bad = session
        .events
        .iter()
        .filter(|e| {
            matches!(e.event, Event::Malformed(_) | Event::Nak { .. } | Event::Hello { matches: false, .. })
                || matches!(e.event, Event::Ack { status, .. } if status != Status::Accepted)
        })
        .count();
    let hello = session.events.iter().any(|e| matches!(e.event, Event::Hello { matches: true, .. }));
    let foreign = session.events.iter().any(|e| matches!(e.event, Event::Hello { matches: false, .. }));
    if foreign {
        s += "the firmware was built from another model: its telemetry is read with this model's layout\n";
    } else if !hello {
        s += "no hello from the firmware: is it running, and built from this model?\n";
    }
    (s, bad == 0 && hello && !samples.is_empty())
}

fn write_outputs(args: &MonitorArgs, session: &Session) -> Result<(), String> {
    let write = |path: &Path, text: &str| -> Result<(), String> {
        let r = if args.force {
            rip_codegen::private::replace_file(path, text.as_bytes())
        } else {
            rip_codegen::private::write_new(path, text.as_bytes())
        };
        r.map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("wrote {}", path.display());
        Ok(())
    };
    if let Some(p) = &args.csv {
        write(p, &session.csv())?;
    }
    if let Some(p) = &args.plot {
        write(p, &session.svg()?)?;
    }
    Ok(())
}

fn pil_mode(args: &MonitorArgs, model: &Model, bytes: &[u8], target: &str) -> Exit {
    let name = if target.is_empty() { model.target.as_ref().map_or("", |t| t.name.as_str()) } else { target };
    let Some(chip) = Chip::from_target(name) else {
        return invalid(&format!(
            "`rip monitor --pil` runs on an emulated chip: cortex-m4, stm32f4 or atmega328p, not `{}`",
            name.escape_debug()
        ));
    };
    let scenario = match super::pil::pick_scenario(model, args.scenario.as_deref(), args.duration.as_deref(), false) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let layout = match pil::files(model, bytes, chip)
        .map_err(|e| e.to_string())
        .and_then(|(prog, _)| Layout::of(&prog, &rip_codegen::sha256_hex(bytes)))
    {
        Ok(l) => l,
        Err(e) => return invalid(&format!("{}: {e}", args.model.display())),
    };
    let mut actions = Vec::new();
    for s in &args.writes {
        match parse_set(&layout, s) {
            Ok((t, param, value)) => actions.push((t, Action::Send(Frame::Write { param, value }))),
            Err(e) => return invalid(&e),
        }
    }
    let dir =
        args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name).join(format!("monitor-{chip}")));
    eprintln!("monitor: `{}` on {chip} (PIL), scenario {}, {:.1} s", model.name, scenario.name, scenario.duration);
    let run = match monitor::run(model, bytes, chip, &scenario, &dir, actions) {
        Ok(r) => r,
        Err(PilError::ToolMissing(t)) => {
            eprintln!("error: {} missing: apt-get install {}", t.name, t.package);
            return Exit::ToolMissing;
        }
        Err(e @ PilError::Codegen(_)) => return invalid(&format!("{}: {e}", args.model.display())),
        Err(e) => {
            eprintln!("error: {e}");
            return Exit::Failed;
        }
    };
    for e in &run.session.events {
        if let Some(line) = describe(&run.session, &e.event) {
            println!("t = {:>7.3} s  {}", e.t, terminal::safe(&line));
        }
    }
    let (text, ok) = summary(&run.session);
    print!("{}", terminal::safe(&text));
    if let Err(e) = write_outputs(args, &run.session) {
        eprintln!("error: {e}");
        return Exit::Failed;
    }
    if ok { Exit::Ok } else { Exit::Failed }
}

/// What the stdin thread hands over.
enum Command {
    Set(String, String),
    Read(String),
    Quit,
    Bad(String),
}

fn parse_command(line: &str) -> Option<Command> {
    let mut words = line.split_whitespace();
    Some(match words.next()? {
        "set" => match (words.next(), words.collect::<Vec<_>>().join(" ")) {
            (Some(n), v) if !v.is_empty() => Command::Set(n.to_string(), v),
            _ => Command::Bad("usage: set NAME VALUE [UNIT]".into()),
        },
        "read" | "get" => match words.next() {
            Some(n) => Command::Read(n.to_string()),
            None => Command::Bad("usage: read NAME".into()),
        },
        "quit" | "q" | "exit" => Command::Quit,
        other => Command::Bad(format!("unknown command `{other}`: set NAME VALUE, read NAME, quit")),
    })
}

fn port_mode(args: &MonitorArgs, model: &Model, bytes: &[u8]) -> Exit {
    let Some(dev) = &args.port else { return invalid("give --port DEV or --pil") };
    let target = match rip_model::target::find(model.target.as_ref().map_or("c", |t| t.name.as_str())) {
        Some(t) => t,
        None => return invalid("the model's target is unknown"),
    };
    let layout = match rip_codegen::generate(model, bytes, target)
        .map_err(|e| e.to_string())
        .and_then(|g| Layout::of(&g.program, &rip_codegen::sha256_hex(bytes)))
    {
        Ok(l) => l,
        Err(e) => return invalid(&format!("{}: {e}", args.model.display())),
    };
    let mut scheduled = Vec::new();
    for s in &args.writes {
        match parse_set(&layout, s) {
            Ok(x) => scheduled.push(x),
            Err(e) => return invalid(&e),
        }
    }
    scheduled.sort_by(|a, b| a.0.total_cmp(&b.0));
    let duration = match args.duration.as_deref().map(parse_quantity) {
        None => None,
        Some(Ok(q)) if q.dim == Dim::TIME && q.si > 0.0 => Some(q.si),
        Some(_) => return invalid("--duration: expected a positive time (\"10 s\")"),
    };
    let baud = args.baud.unwrap_or(layout.baud);
    let mut port = match serialport::new(dev.to_string_lossy(), baud).timeout(Duration::from_millis(20)).open() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: cannot open {} at {baud} baud: {e}", dev.display());
            return Exit::Failed;
        }
    };
    let (tx, rx) = std::sync::mpsc::channel();
    // With --duration the session runs its time even when stdin is closed (a script, cron).
    let quit_at_eof = duration.is_none();
    std::thread::spawn(move || {
        for line in std::io::stdin().lines() {
            let Ok(line) = line else { break };
            if let Some(c) = parse_command(&line) {
                if tx.send(c).is_err() {
                    break;
                }
            }
        }
        if quit_at_eof {
            let _ = tx.send(Command::Quit);
        }
    });
    let live = !args.quiet && std::io::stderr().is_terminal();
    eprintln!(
        "monitor: `{}` on {} at {baud} baud; commands: set NAME VALUE, read NAME, quit",
        model.name,
        dev.display()
    );
    let mut session = Session::new(layout);
    let started = Instant::now();
    // A board that is already running sent its hello long ago: ask again.
    let identify = session.request(Frame::Identify, 0.0);
    if let Err(e) = port.write_all(&identify) {
        eprintln!("error: writing to {}: {e}", dev.display());
        return Exit::Failed;
    }
    let mut buf = [0u8; 256];
    let mut shown = 0;
    let mut last_view = Instant::now();
    let mut failed = false;
    // Whether the firmware's hello named this model (None until it arrives).
    let mut identity: Option<bool> = None;
    loop {
        let t = started.elapsed().as_secs_f64();
        if duration.is_some_and(|d| t >= d) {
            break;
        }
        let mut out = Vec::new();
        // A write goes only to this model's firmware: its indices are this model's parameters.
        // Until the hello answers the identify request, scheduled writes wait.
        while identity.is_some() && scheduled.first().is_some_and(|s| s.0 <= t) {
            let (_, param, value) = scheduled.remove(0);
            match identity {
                Some(true) => out.extend(session.request(Frame::Write { param, value }, t)),
                _ => eprintln!(
                    "not sent: the firmware is not `{}`'s, so its parameters may differ",
                    session.layout.model
                ),
            }
        }
        match rx.try_recv() {
            Ok(Command::Quit) => break,
            Ok(Command::Set(name, value)) => match (identity, session.layout.check_write(&name, &value)) {
                (Some(true), Ok((param, value))) => out.extend(session.request(Frame::Write { param, value }, t)),
                (_, Err(e)) => eprintln!("not sent: {}", terminal::safe(&e)),
                (Some(false), Ok(_)) => {
                    eprintln!(
                        "not sent: the firmware is not `{}`'s, so its parameters may differ",
                        session.layout.model
                    )
                }
                (None, Ok(_)) => eprintln!("not sent: no hello from the firmware yet"),
            },
            Ok(Command::Read(name)) => match session.layout.params.iter().position(|p| p.name == name) {
                Some(i) => out.extend(session.request(Frame::Read { param: i as u8 }, t)),
                None => eprintln!("no live parameter `{}`", terminal::safe(&name)),
            },
            Ok(Command::Bad(m)) => eprintln!("{}", terminal::safe(&m)),
            Err(_) => {}
        }
        if !out.is_empty() {
            if let Err(e) = port.write_all(&out) {
                eprintln!("error: writing to {}: {e}", dev.display());
                failed = true;
                break;
            }
        }
        match port.read(&mut buf) {
            Ok(n) => {
                session.receive(&buf[..n], t);
            }
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => {
                eprintln!("error: reading {}: {e}", dev.display());
                failed = true;
                break;
            }
        }
        for e in &session.events[shown..] {
            if let Event::Hello { matches, .. } = e.event {
                identity.get_or_insert(matches);
            }
            if let Some(line) = describe(&session, &e.event) {
                if live {
                    eprint!("\r\x1b[K");
                }
                println!("t = {:>7.3} s  {}", e.t, terminal::safe(&line));
            }
        }
        shown = session.events.len();
        if live && last_view.elapsed() > Duration::from_millis(100) {
            last_view = Instant::now();
            eprint!("\r\x1b[K{}", view(&session));
            let _ = std::io::stderr().flush();
        }
    }
    if live {
        eprintln!();
    }
    let (text, ok) = summary(&session);
    print!("{}", terminal::safe(&text));
    if let Err(e) = write_outputs(args, &session) {
        eprintln!("error: {e}");
        return Exit::Failed;
    }
    if ok && !failed { Exit::Ok } else { Exit::Failed }
}

/// The one-line live view: time, gate and direction, each signal's value and recent sparkline.
/// It reads only the last samples, so a long session does not slow the refresh.
fn view(session: &Session) -> String {
    let recent: Vec<(u32, u8, &[f32])> = session
        .events
        .iter()
        .rev()
        .filter_map(|e| match &e.event {
            Event::Telemetry { step, flags, values } => Some((*step, *flags, values.as_slice())),
            _ => None,
        })
        .take(20)
        .collect();
    let Some(&(step, f, last)) = recent.first() else { return "waiting for telemetry…".into() };
    let gate = if f & rip_model::link::flags::GATE_OPEN != 0 { "gate open" } else { "gate OFF " };
    let dir = match (f & rip_model::link::flags::FORWARD != 0, f & rip_model::link::flags::REVERSE != 0) {
        (true, false) => "fwd",
        (false, true) => "rev",
        (false, false) => "off",
        (true, true) => "BOTH",
    };
    let mut s = format!("t = {:>7.2} s  {gate}  {dir}", f64::from(step) * session.layout.period);
    for (i, sig) in session.layout.signals.iter().enumerate() {
        let v: Vec<f32> = recent.iter().rev().map(|x| x.2[i]).collect();
        s += &format!("  {} {:.4} {} {}", sig.name, last[i], sig.unit, sparkline(&v, 20));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparkline_spans_the_range() {
        assert_eq!(sparkline(&[0.0, 1.0, 2.0], 10), "▁▅█");
        assert_eq!(sparkline(&[3.0, 3.0], 10), "▁▁");
        assert_eq!(sparkline(&[0.0, 1.0, 2.0, 3.0], 2), "▁█");
    }

    #[test]
    fn commands_parse() {
        assert!(
            matches!(parse_command("set pid.kp 2 %/count"), Some(Command::Set(n, v)) if n == "pid.kp" && v == "2 %/count")
        );
        assert!(matches!(parse_command("read pid.kp"), Some(Command::Read(n)) if n == "pid.kp"));
        assert!(matches!(parse_command("quit"), Some(Command::Quit)));
        assert!(matches!(parse_command("set pid.kp"), Some(Command::Bad(_))));
        assert!(matches!(parse_command("launch"), Some(Command::Bad(_))));
        assert!(parse_command("   ").is_none());
    }
}

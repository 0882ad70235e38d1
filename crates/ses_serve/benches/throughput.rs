//! `ses serve --clock events` fed by one Zenoh publisher over loopback, beside Zenoh's own
//! put-to-subscriber transport in the same run (issue 18): the time to take in 10,000 events
//! (each registered, its line published), and the put-to-`event`-line latency at a low rate
//! and at 10,000 events a second (p50, p99, printed). The service runs in this process on a
//! free loopback port, multicast scouting off in every session; with `SES_BENCH_SERVE_BIN`
//! set to a built `ses` (`SES_BENCH_SERVE_BIN=target/release/ses cargo bench -p ses_serve`),
//! it runs as that program in a process of its own instead, as it would on a robot, and is
//! stopped (SIGTERM) at the end; `SES_BENCH_SERVE_ARGS` adds arguments to it, split at spaces
//! (`--db /tmp/bench.sqlite`, a file that does not exist yet: the service with its journal).

#![allow(missing_docs, clippy::unwrap_used)]

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use ses_serve::{Clock, ServeOptions};
use ses_sim::runner::NoObserver;
use zenoh::Wait;
use zenoh::qos::CongestionControl;

const N: u32 = 10_000;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn client(port: u16) -> zenoh::Session {
    let mut config = zenoh::Config::default();
    config.insert_json5("mode", r#""client""#).unwrap();
    config.insert_json5("connect/endpoints", &format!(r#"["tcp/127.0.0.1:{port}"]"#)).unwrap();
    config.insert_json5("scouting/multicast/enabled", "false").unwrap();
    zenoh::open(config).wait().unwrap()
}

fn event(i: u32, t: f64) -> Vec<u8> {
    format!(r#"{{"sensor": "ir", "az": {}, "el": 0.0, "t": {t}, "age_limit": 2.0}}"#, f64::from(i % 360) - 179.0)
        .into_bytes()
}

/// The service under test: a thread of this process, or `ses serve` in a process of its own.
enum Service {
    Thread(Arc<AtomicBool>, std::thread::JoinHandle<()>),
    Process(std::process::Child),
}

impl Service {
    fn start(port: u16) -> Self {
        if let Some(bin) = std::env::var_os("SES_BENCH_SERVE_BIN") {
            return Self::spawn(&bin, port);
        }
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let server = {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || {
                let options = ServeOptions {
                    name: "bench".into(),
                    clock: Clock::Events,
                    listen: vec![format!("tcp/127.0.0.1:{port}")],
                    queue: 1 << 20,
                    ..ServeOptions::default()
                };
                let mut ready = || ready_tx.send(()).unwrap();
                ses_serve::serve(&options, None, &stop, &mut NoObserver, &mut ready).unwrap();
            })
        };
        ready_rx.recv_timeout(Duration::from_secs(30)).unwrap();
        println!("service: a thread of the bench");
        Self::Thread(stop, server)
    }

    fn spawn(bin: &std::ffi::OsStr, port: u16) -> Self {
        use std::io::BufRead as _;
        let extra = std::env::var("SES_BENCH_SERVE_ARGS").unwrap_or_default();
        let mut child = std::process::Command::new(bin)
            .args(["serve", "--name", "bench", "--clock", "events", "--queue", "1048576"])
            .args(["--listen", &format!("tcp/127.0.0.1:{port}")])
            .args(extra.split_whitespace())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
                tx.send(line).ok();
            }
        });
        let line = rx.recv_timeout(Duration::from_secs(30)).unwrap();
        assert!(line.contains("ready"), "{line}");
        println!("service: {} in a process of its own {extra}", std::path::Path::new(bin).display());
        Self::Process(child)
    }

    fn stop(self) {
        match self {
            Self::Thread(stop, server) => {
                stop.store(true, Ordering::Relaxed);
                server.join().unwrap();
            }
            Self::Process(mut child) => {
                std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
                let started = Instant::now();
                while child.try_wait().unwrap().is_none() {
                    if started.elapsed() > Duration::from_secs(30) {
                        child.kill().ok();
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        }
    }
}

fn benches(c: &mut Criterion) {
    let port = free_port();
    let service = Service::start(port);
    let publisher = client(port);
    let listener = client(port);
    let mut clock = 0.0_f64;

    let mut group = c.benchmark_group("serve_10k_events");
    group.sample_size(10);
    // Zenoh alone: 10,000 puts of an event's payload to a subscriber in another session.
    // (Counted in a callback: a FIFO that is read only after the puts would fill and hold
    // the blocking puts back for ever.)
    let received = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let raw = {
        let received = Arc::clone(&received);
        listener
            .declare_subscriber("bench/raw")
            .callback(move |_| {
                received.fetch_add(1, Ordering::Relaxed);
            })
            .wait()
            .unwrap()
    };
    std::thread::sleep(Duration::from_millis(300));
    group.bench_function("zenoh_put_to_subscriber", |b| {
        b.iter(|| {
            let target = received.load(Ordering::Relaxed) + u64::from(N);
            for i in 0..N {
                publisher.put("bench/raw", event(i, 0.0)).congestion_control(CongestionControl::Block).wait().unwrap();
            }
            while received.load(Ordering::Relaxed) < target {
                std::thread::yield_now();
            }
        });
    });
    drop(raw);
    // The service: 10,000 events put, then a focus query that queues behind them.
    group.bench_function("ses_serve_clock_events", |b| {
        b.iter(|| {
            for i in 0..N {
                clock += 1e-4;
                publisher
                    .put("ses/bench/event/ir", event(i, clock))
                    .congestion_control(CongestionControl::Block)
                    .wait()
                    .unwrap();
            }
            let replies = publisher.get("ses/bench/focus").timeout(Duration::from_secs(60)).wait().unwrap();
            replies.recv().unwrap().result().unwrap();
        });
    });
    group.finish();

    // Latency at a low rate: put one event, time until its `event` line arrives.
    let lines =
        listener.declare_subscriber("ses/bench/out/event").with(zenoh::handlers::RingChannel::new(16)).wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let mut latencies: Vec<f64> = Vec::new();
    for i in 0..1_000 {
        clock += 1e-3;
        let started = Instant::now();
        publisher
            .put("ses/bench/event/ir", event(i, clock))
            .congestion_control(CongestionControl::Block)
            .wait()
            .unwrap();
        lines.recv_timeout(Duration::from_secs(5)).unwrap().unwrap();
        latencies.push(started.elapsed().as_secs_f64() * 1e6);
        std::thread::sleep(Duration::from_micros(100));
    }
    latencies.sort_by(f64::total_cmp);
    println!(
        "put to event line, 1,000 events one at a time: p50 {:.0} us, p99 {:.0} us",
        latencies[latencies.len() / 2],
        latencies[latencies.len() * 99 / 100]
    );
    drop(lines);
    latency_at_rate(&publisher, &listener, &mut clock);
    service.stop();
}

/// Latency under load: 20,000 events put at 10,000 a second (each on a fixed schedule), the
/// time from each one's scheduled put to its `event` line, and the rate achieved.
fn latency_at_rate(publisher: &zenoh::Session, listener: &zenoh::Session, clock: &mut f64) {
    const COUNT: usize = 20_000;
    const PERIOD: Duration = Duration::from_micros(100);
    let base = *clock + 1.0;
    let received: Arc<std::sync::Mutex<Vec<Option<Instant>>>> = Arc::new(std::sync::Mutex::new(vec![None; COUNT]));
    let lines = {
        let received = Arc::clone(&received);
        listener
            .declare_subscriber("ses/bench/out/event")
            .callback(move |sample| {
                let now = Instant::now();
                let Ok(line) = serde_json::from_slice::<serde_json::Value>(&sample.payload().to_bytes()) else {
                    return;
                };
                let Some(t) = line["t"].as_f64() else { return };
                let i = ((t - base) / PERIOD.as_secs_f64()).round();
                if (0.0..COUNT as f64).contains(&i) {
                    received.lock().unwrap()[i as usize] = Some(now);
                }
            })
            .wait()
            .unwrap()
    };
    std::thread::sleep(Duration::from_millis(300));
    let started = Instant::now();
    let mut scheduled = Vec::with_capacity(COUNT);
    for i in 0..COUNT {
        let at = started + PERIOD * i as u32;
        if let Some(wait) = at.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let t = base + i as f64 * PERIOD.as_secs_f64();
        publisher
            .put("ses/bench/event/ir", event(i as u32, t))
            .congestion_control(CongestionControl::Block)
            .wait()
            .unwrap();
        scheduled.push(at);
    }
    let sent_in = started.elapsed();
    let deadline = Instant::now() + Duration::from_secs(30);
    while received.lock().unwrap().iter().any(Option::is_none) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    drop(lines);
    *clock = base + COUNT as f64 * PERIOD.as_secs_f64();
    let got = received.lock().unwrap();
    let mut latencies: Vec<f64> = got
        .iter()
        .zip(&scheduled)
        .filter_map(|(r, s)| r.map(|r| r.saturating_duration_since(*s).as_secs_f64() * 1e6))
        .collect();
    latencies.sort_by(f64::total_cmp);
    let n = latencies.len();
    if n == 0 {
        println!("at 10,000 events/s: no event line arrived");
        return;
    }
    println!(
        "put to event line at 10,000 events/s ({COUNT} events, put in {:.2} s, {n} lines arrived): \
         p50 {:.0} us, p99 {:.0} us, max {:.0} us",
        sent_in.as_secs_f64(),
        latencies[n / 2],
        latencies[n * 99 / 100],
        latencies[n - 1]
    );
}

criterion_group!(serve, benches);
criterion_main!(serve);

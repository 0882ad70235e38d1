//! `ses serve --clock events` fed by one Zenoh publisher over loopback, beside Zenoh's own
//! put-to-subscriber transport in the same run (issue 18): the time to take in 10,000 events
//! (each registered, its line published), and the put-to-`event`-line latency at a low rate
//! and at 10,000 events a second (p50, p99, printed). The service runs in this process on a free loopback port, multicast
//! scouting off in every session.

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

fn benches(c: &mut Criterion) {
    let port = free_port();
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
    stop.store(true, Ordering::Relaxed);
    server.join().unwrap();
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

//! A finished recorder leaves no thread behind (each blueprint used to keep its memory
//! stream's two threads alive: a long-lived process, the live service or the Python
//! package, grew by four threads per recording). Its own test binary: a thread count is
//! only meaningful in a process that runs nothing else at the same time.

#![cfg(target_os = "linux")]

use ses_core::{BindingOptions, EventInput, Ses, SesOptions};
use ses_rerun::Recorder;

fn threads() -> usize {
    std::fs::read_dir("/proc/self/task").map_or(0, Iterator::count)
}

fn one_recording(dir: &std::path::Path, i: usize) {
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).expect("an SES");
    let mut rec = Recorder::create(&dir.join(format!("r{i}.rrd")), "ses_test").expect("a recorder");
    rec.log_dome(ses.dome()).expect("the dome");
    rec.set_time(1.0);
    let id = ses.post(EventInput::new("ir_motion", "ir", 20.0, Some(0.0)), 1.0).expect("an event");
    rec.log_event(ses.event(id).expect("the event")).expect("a row");
    let scan = ses.scan(1.0).expect("a scan");
    rec.log_scan(&ses, &scan).expect("a scan's rows");
    rec.frame_world([0.0, 0.0, 0.5], 2.0).expect("a framing");
    rec.finish().expect("the recording closes");
}

#[test]
fn finished_recorders_leave_no_threads() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    one_recording(dir.path(), 0);
    let after_one = threads();
    for i in 1..6 {
        one_recording(dir.path(), i);
    }
    assert_eq!(threads(), after_one, "five more recordings changed the number of threads");
}

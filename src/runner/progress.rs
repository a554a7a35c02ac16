//! The progress of a run on stderr: a bar on a terminal, plain lines through a pipe
//! (`ROTORSWEEP_PROGRESS=lines`), nothing otherwise.

use indicatif::{ProgressBar, ProgressStyle};

/// Progress as plain lines on stderr, about one a second (`ROTORSWEEP_PROGRESS=lines`: for
/// a caller that reads stderr through a pipe, such as the Python package in a notebook).
#[derive(Debug, Default)]
struct ProgressLines {
    line: std::sync::Mutex<String>,
    /// The last line printed (a redraw of the same state prints nothing).
    last: std::sync::Mutex<String>,
}

impl indicatif::TermLike for ProgressLines {
    fn width(&self) -> u16 {
        80
    }
    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.write_str(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        self.line.lock().expect("progress line").push_str(s);
        Ok(())
    }
    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        let mut line = self.line.lock().expect("progress line");
        let mut last = self.last.lock().expect("progress line");
        let text = line.trim();
        if !text.is_empty() && text != last.as_str() {
            crate::say!("{text}");
            *last = text.to_string();
        }
        line.clear();
        Ok(())
    }
}

pub fn progress_bar(total: u64, show: bool) -> ProgressBar {
    if std::env::var("ROTORSWEEP_PROGRESS").is_ok_and(|v| v == "lines") {
        let target =
            indicatif::ProgressDrawTarget::term_like_with_hz(Box::new(ProgressLines::default()), 1);
        let bar = ProgressBar::with_draw_target(Some(total), target);
        bar.set_style(
            ProgressStyle::with_template(
                "rotorsweep: {percent:>3}% of the instance-steps, {elapsed} elapsed, ETA {eta}",
            )
            .expect("static template"),
        );
        return bar;
    }
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} ETA {eta}",
        )
        .expect("static template"),
    );
    bar
}

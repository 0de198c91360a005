//! Which frames a render draws: frame specs as render farms write them (`1-100`, `1-100x2`,
//! `3,5,10-20`), `--frame-start/--frame-end/--frame-step`, a plain count (`--frames 48`, frames
//! 0 to 47), and `--shard I/N`. Frame numbers are absolute: frame `f` is drawn at
//! `time + f / fps` whichever worker draws it.

use sdfc_ir::limits::MAX_FRAMES;

/// The largest frame number (frame numbers fill `%04d` patterns and timestamps).
pub const MAX_FRAME_NUMBER: u64 = 9_999_999;

/// Frames in order, without repeats, from a spec. A spec that is one whole number is a count.
pub fn parse_spec(spec: &str) -> Result<Vec<u64>, String> {
    let spec = spec.trim();
    let number = |s: &str| -> Result<u64, String> {
        let n: u64 =
            s.trim().parse().map_err(|_| format!("`{s}` in the frame spec `{spec}` is not a frame number (a whole number from 0)"))?;
        if n > MAX_FRAME_NUMBER {
            return Err(format!("frame {n} is beyond the last frame number, {MAX_FRAME_NUMBER}"));
        }
        Ok(n)
    };
    if !spec.contains(['-', ',', 'x']) {
        let n = number(spec)?;
        if n == 0 {
            return Err("--frames needs at least one frame".into());
        }
        return range(0, n - 1, 1);
    }
    let mut out: Vec<u64> = vec![];
    let mut seen = std::collections::HashSet::new();
    for item in spec.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err(format!("the frame spec `{spec}` has an empty item"));
        }
        let (span, step) = match item.split_once('x') {
            Some((a, b)) => (a, number(b)?),
            None => (item, 1),
        };
        let frames = match span.split_once('-') {
            Some((a, b)) => range(number(a)?, number(b)?, step)?,
            None if step == 1 => vec![number(span)?],
            None => return Err(format!("`{item}`: a step (`x{step}`) needs a range such as 1-100x{step}")),
        };
        for f in frames {
            if seen.insert(f) {
                out.push(f);
            }
            if out.len() as u64 > MAX_FRAMES as u64 {
                return Err(format!("the frame spec `{spec}` has more than {MAX_FRAMES} frames"));
            }
        }
    }
    Ok(out)
}

/// `start..=end` by `step`.
pub fn range(start: u64, end: u64, step: u64) -> Result<Vec<u64>, String> {
    if step == 0 {
        return Err("a frame step must be at least 1".into());
    }
    if end < start {
        return Err(format!("the frame range {start}-{end} ends before it starts"));
    }
    if end > MAX_FRAME_NUMBER {
        return Err(format!("frame {end} is beyond the last frame number, {MAX_FRAME_NUMBER}"));
    }
    let count = (end - start) / step + 1;
    if count > MAX_FRAMES as u64 {
        return Err(format!("the frame range {start}-{end} has {count} frames, more than {MAX_FRAMES}"));
    }
    Ok((0..count).map(|k| start + k * step).collect())
}

/// `I/N`: shard `I` of `N`, `0 ≤ I < N`.
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let bad = || format!("--shard takes I/N with 0 <= I < N (such as 0/4), found `{s}`");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Shard `i` of `n`: every `n`-th frame of the list, from the `i`-th. Interleaved rather than in
/// chunks, so that the shards of an animation whose cost changes over time (a camera moving
/// into detail) take about as long as each other, and the first frames of every part of the
/// shot are done early.
pub fn shard(frames: &[u64], i: u64, n: u64) -> Vec<u64> {
    frames.iter().enumerate().filter(|(k, _)| *k as u64 % n == i).map(|(_, &f)| f).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_as_render_managers_write_them() {
        let ok = |s: &str| parse_spec(s).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert_eq!(ok("3"), vec![0, 1, 2], "a whole number is a count, as before");
        assert_eq!(ok("1-5"), vec![1, 2, 3, 4, 5]);
        assert_eq!(ok("1-10x3"), vec![1, 4, 7, 10]);
        assert_eq!(ok("3,5,10-12"), vec![3, 5, 10, 11, 12]);
        assert_eq!(ok("7-7"), vec![7]);
        assert_eq!(ok("1-3, 2-4"), vec![1, 2, 3, 4], "repeats are drawn once");
        for bad in ["0", "", "5-3", "1-10x0", "a-3", "3,,4", "-2", "4x2", "1-99999999", "0-100000"] {
            assert!(parse_spec(bad).is_err(), "{bad:?} should be refused");
        }
    }

    #[test]
    fn shards_cover_the_frames_exactly_once() {
        let frames = parse_spec("1-97x2,200-230").unwrap();
        for n in 1..=9 {
            let mut seen: Vec<u64> = (0..n).flat_map(|i| shard(&frames, i, n)).collect();
            assert_eq!(seen.len(), frames.len(), "{n} shards");
            seen.sort();
            let mut want = frames.clone();
            want.sort();
            assert_eq!(seen, want, "{n} shards");
        }
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        for bad in ["4/4", "1/0", "x/2", "3", "-1/2"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}

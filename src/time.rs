//! Minimal UTC handling: RFC 3339 timestamps to year, day of year and seconds.

/// A UTC instant split the way NRLMSISE-00 wants it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UtcTime {
    pub year: i32,
    /// Day of year, 1-based.
    pub day_of_year: u32,
    /// Seconds since 00:00 UTC of that day.
    pub seconds_of_day: f64,
}

fn is_leap(y: i32) -> bool {
    (y % 4 == 0 && y % 100 != 0) || y % 400 == 0
}

/// Parses `YYYY-MM-DDTHH:MM:SS[.fff]Z` (also `+00:00`). Returns `None` if malformed.
pub fn parse_utc(s: &str) -> Option<UtcTime> {
    let s = s.trim();
    let body = s.strip_suffix('Z').or_else(|| s.strip_suffix("+00:00"))?;
    let (date, time) = body.split_once(['T', ' '])?;
    let mut d = date.split('-');
    let year: i32 = d.next()?.parse().ok()?;
    let month: u32 = d.next()?.parse().ok()?;
    let day: u32 = d.next()?.parse().ok()?;
    if d.next().is_some() || !(1..=12).contains(&month) {
        return None;
    }
    let mut t = time.split(':');
    let hh: u32 = t.next()?.parse().ok()?;
    let mm: u32 = t.next()?.parse().ok()?;
    let ss: f64 = t.next()?.parse().ok()?;
    if t.next().is_some() || hh > 23 || mm > 59 || !(0.0..61.0).contains(&ss) {
        return None;
    }
    let mdays = [31, if is_leap(year) { 29 } else { 28 }, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    if day == 0 || day > mdays[(month - 1) as usize] {
        return None;
    }
    let doy = mdays[..(month - 1) as usize].iter().sum::<u32>() + day;
    Some(UtcTime { year, day_of_year: doy, seconds_of_day: hh as f64 * 3600.0 + mm as f64 * 60.0 + ss })
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn parses_the_draconid_date() {
        let t = parse_utc("2005-10-08T16:05:00Z").unwrap();
        assert_eq!(t.year, 2005);
        assert_eq!(t.day_of_year, 281);
        assert_eq!(t.seconds_of_day, 16.0 * 3600.0 + 300.0);
        assert_eq!(parse_utc("2004-12-31T00:00:00Z").unwrap().day_of_year, 366);
        assert!(parse_utc("2005-13-08T16:05:00Z").is_none());
        assert!(parse_utc("2005-02-29T00:00:00Z").is_none());
        assert!(parse_utc("yesterday").is_none());
    }
}

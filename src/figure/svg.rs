//! A tiny SVG writer: elements with escaped attributes and text, numbers printed with a
//! fixed, short precision (so snapshot tests of the text are stable across platforms), and
//! one `<style>` block per figure whose rules are scoped under the figure's root class (so
//! several figures inlined in one HTML page do not restyle each other, and a page can
//! restyle them by class).
//!
//! Written by hand rather than with a crate: the `svg` crate (0.18) is a string builder with
//! a node tree on top that prints numbers with Rust's full `Display` precision (snapshots
//! would change with the last bit of a float) and adds nothing the figures need beyond
//! escaping, which is a dozen lines here. Text stays `<text>` elements, never paths, so a
//! figure can be searched and edited (Inkscape, LaTeX's `svg` package).

use std::fmt::Write as _;

/// The XML escape of `s` for text and attribute values (`&`, `<`, `>`, `"`, `'`); control
/// characters XML 1.0 does not allow are dropped.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{fffe}' || c == '\u{ffff}' => {}
            c => out.push(c),
        }
    }
    out
}

/// `x` with at most two decimals, trailing zeros and a negative zero removed (`12`, `3.5`,
/// `-0.25`); non-finite values print as `0`.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "0".into();
    }
    let r = (x * 100.0).round() / 100.0;
    let mut s = format!("{r:.2}");
    while s.ends_with('0') {
        s.pop();
    }
    if s.ends_with('.') {
        s.pop();
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// A share in `[0, 1]` as a whole percentage (`"87%"`).
pub fn percent(x: f64) -> String {
    format!("{}%", (x * 100.0).round() as i64)
}

/// The approximate width in px of `text` in the figures' monospace font of size `font`
/// (0.6 em per character, which holds for DejaVu Sans Mono, Menlo and Consolas).
pub fn text_width(text: &str, font: f64) -> f64 {
    text.chars().count() as f64 * 0.6 * font
}

/// The figures' font stack (monospace, so the layout's character cells fit the labels).
pub const FONT: &str = "DejaVu Sans Mono, Menlo, Consolas, monospace";

/// An SVG document being written.
#[derive(Debug, Clone)]
pub struct Svg {
    out: String,
    open: Vec<&'static str>,
}

impl Svg {
    /// Starts a document of `width` × `height` px whose root has class `bnlab-figure` and
    /// `class`; `style` holds CSS rules, each selector written under `.class` (a rule
    /// `text, rect { ... }` becomes `.class text, .class rect { ... }`; a selector starting
    /// with `&` is the root itself).
    pub fn new(width: f64, height: f64, class: &str, style: &[&str]) -> Svg {
        Svg::with_attrs(width, height, class, &[], style)
    }

    /// As [`Svg::new`], with extra attributes on the root (`data-node`, ...).
    pub fn with_attrs(
        width: f64,
        height: f64,
        class: &str,
        attrs: &[(&str, &str)],
        style: &[&str],
    ) -> Svg {
        let mut out = String::new();
        let (w, h) = (num(width.ceil()), num(height.ceil()));
        let _ = write!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"bnlab-figure {c}\" \
             width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"{f}\"",
            c = esc(class),
            f = esc(FONT),
        );
        for (k, v) in attrs {
            let _ = write!(out, " {k}=\"{}\"", esc(v));
        }
        out.push_str(">\n");
        out.push_str("<style>\n");
        for rule in style {
            let (selectors, body) = rule.split_at(rule.find('{').unwrap_or(rule.len()));
            let scoped: Vec<String> = selectors
                .split(',')
                .map(|sel| {
                    let sel = sel.trim();
                    match sel.strip_prefix('&') {
                        Some(rest) => format!(".{class}{rest}"),
                        None => format!(".{class} {sel}"),
                    }
                })
                .collect();
            let _ = writeln!(out, "{} {}", scoped.join(", "), body.trim());
        }
        out.push_str("</style>\n");
        Svg {
            out,
            open: vec!["svg"],
        }
    }

    fn attrs(&mut self, attrs: &[(&str, &str)]) {
        for (k, v) in attrs {
            let _ = write!(self.out, " {k}=\"{}\"", esc(v));
        }
    }

    /// Opens element `tag` with `attrs` (values escaped here); close it with [`Svg::close`].
    pub fn open(&mut self, tag: &'static str, attrs: &[(&str, &str)]) {
        self.out.push('<');
        self.out.push_str(tag);
        self.attrs(attrs);
        self.out.push_str(">\n");
        self.open.push(tag);
    }

    /// Closes the element opened last.
    pub fn close(&mut self) {
        if let Some(tag) = self.open.pop() {
            let _ = writeln!(self.out, "</{tag}>");
        }
    }

    /// An empty element `<tag .../>`.
    pub fn leaf(&mut self, tag: &str, attrs: &[(&str, &str)]) {
        self.out.push('<');
        self.out.push_str(tag);
        self.attrs(attrs);
        self.out.push_str("/>\n");
    }

    /// An element holding only `text` (escaped here): `<text>`, `<title>`, `<tspan>`.
    pub fn text_el(&mut self, tag: &str, attrs: &[(&str, &str)], text: &str) {
        self.out.push('<');
        self.out.push_str(tag);
        self.attrs(attrs);
        let _ = writeln!(self.out, ">{}</{tag}>", esc(text));
    }

    /// A `<text>` element at (`x`, `y`) with `class` (empty: none) and extra attributes.
    pub fn text(&mut self, x: f64, y: f64, class: &str, extra: &[(&str, &str)], text: &str) {
        let (x, y) = (num(x), num(y));
        let mut a: Vec<(&str, &str)> = vec![("x", &x), ("y", &y)];
        if !class.is_empty() {
            a.push(("class", class));
        }
        a.extend_from_slice(extra);
        self.text_el("text", &a, text);
    }

    /// A `<title>` (the browser's tooltip of its parent element).
    pub fn title(&mut self, text: &str) {
        self.text_el("title", &[], text);
    }

    /// A `<rect>` with `class` (empty: none) and extra attributes.
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, class: &str, extra: &[(&str, &str)]) {
        let (x, y, w, h) = (num(x), num(y), num(w.max(0.0)), num(h.max(0.0)));
        let mut a: Vec<(&str, &str)> = vec![("x", &x), ("y", &y), ("width", &w), ("height", &h)];
        if !class.is_empty() {
            a.push(("class", class));
        }
        a.extend_from_slice(extra);
        self.leaf("rect", &a);
    }

    /// A `<line>` from (`x1`, `y1`) to (`x2`, `y2`) with `class`.
    pub fn line(&mut self, (x1, y1): (f64, f64), (x2, y2): (f64, f64), class: &str) {
        let (a, b, c, d) = (num(x1), num(y1), num(x2), num(y2));
        self.leaf(
            "line",
            &[
                ("x1", &a),
                ("y1", &b),
                ("x2", &c),
                ("y2", &d),
                ("class", class),
            ],
        );
    }

    /// A `<path>` with data `d` and `class`.
    pub fn path(&mut self, d: &str, class: &str) {
        self.leaf("path", &[("d", d), ("class", class)]);
    }

    /// Closes every open element and returns the document.
    pub fn finish(mut self) -> String {
        while !self.open.is_empty() {
            self.close();
        }
        self.out
    }
}

/// Path data through `points`: `M x y` then `L` segments.
pub fn polyline(points: &[(f64, f64)]) -> String {
    let mut d = String::new();
    for (k, &(x, y)) in points.iter().enumerate() {
        let _ = write!(
            d,
            "{}{} {}",
            if k == 0 { "M" } else { " L" },
            num(x),
            num(y)
        );
    }
    d
}

/// A colour between white (`t` = 0) and a dark blue (`t` = 1), through the light blues of a
/// sequential scale (ColorBrewer's Blues), as `#rrggbb`; `t` is clamped to `[0, 1]`.
pub fn blues(t: f64) -> String {
    const STOPS: [(f64, f64, f64); 5] = [
        (255.0, 255.0, 255.0),
        (198.0, 219.0, 239.0),
        (107.0, 174.0, 214.0),
        (33.0, 113.0, 181.0),
        (8.0, 48.0, 107.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = t * (STOPS.len() - 1) as f64;
    let k = (pos.floor() as usize).min(STOPS.len() - 2);
    let f = pos - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// Whether text on a cell of colour [`blues`]`(t)` should be white (dark cells) or black.
pub fn light_text_on(t: f64) -> bool {
    t > 0.55
}

/// A categorical palette for states (Tableau 10), cycled.
pub fn state_colour(k: usize) -> &'static str {
    const P: [&str; 10] = [
        "#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
        "#9c755f", "#bab0ac",
    ];
    P[k % P.len()]
}

/// "Nice" axis ticks covering `[lo, hi]`: about `target` values at a step of 1, 2 or 5 times
/// a power of ten, all inside the range.
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return if lo.is_finite() { vec![lo] } else { Vec::new() };
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick value printed short: integers without decimals, others with up to three
/// significant decimals (`0.25`, `1.5`, `-3`).
pub fn tick_label(v: f64) -> String {
    if v == v.round() && v.abs() < 1e9 {
        return format!("{}", v as i64);
    }
    let mut s = format!("{v:.3}");
    while s.ends_with('0') {
        s.pop();
    }
    if s.ends_with('.') {
        s.pop();
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// Splits `items` joined by `", "` after `head` into lines of at most `width` characters
/// (an item longer than a line gets a line of its own).
pub fn wrap_list(head: &str, items: &[String], width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = head.to_string();
    for (k, item) in items.iter().enumerate() {
        let piece = if k + 1 < items.len() {
            format!("{item},")
        } else {
            item.clone()
        };
        let sep = if cur.is_empty() || cur.ends_with(' ') {
            ""
        } else {
            " "
        };
        if !cur.trim().is_empty() && cur.chars().count() + sep.len() + piece.chars().count() > width
        {
            lines.push(std::mem::take(&mut cur));
            cur.push_str("    ");
        }
        let sep = if cur.is_empty() || cur.ends_with(' ') {
            ""
        } else {
            " "
        };
        cur.push_str(sep);
        cur.push_str(&piece);
    }
    if !cur.trim().is_empty() {
        lines.push(cur);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(
            esc("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;"
        );
        assert_eq!(esc("x\u{1}y"), "xy");
        assert_eq!(num(12.0), "12");
        assert_eq!(num(3.5), "3.5");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(1.0 / 3.0), "0.33");
        assert_eq!(num(f64::NAN), "0");
        assert_eq!(percent(0.875), "88%");
    }

    #[test]
    fn documents_are_closed_and_styles_scoped() {
        let mut s = Svg::new(
            10.0,
            20.0,
            "t",
            &["text, .a rect { fill: red; }", "& { background: #fff; }"],
        );
        s.open("g", &[("class", "a\"b")]);
        s.text(1.0, 2.0, "", &[], "x < y");
        let d = s.finish();
        assert!(d.contains(".t text, .t .a rect { fill: red; }"), "{d}");
        assert!(d.contains(".t { background: #fff; }"), "{d}");
        assert!(d.contains("class=\"a&quot;b\""), "{d}");
        assert!(d.contains(">x &lt; y</text>"), "{d}");
        assert!(d.ends_with("</g>\n</svg>\n"), "{d}");
    }

    #[test]
    fn colours_ticks_and_wrapping() {
        assert_eq!(blues(0.0), "#ffffff");
        assert_eq!(blues(1.0), "#08306b");
        assert_eq!(blues(2.0), "#08306b");
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t: Vec<String> = ticks(0.3, 0.9, 3).into_iter().map(tick_label).collect();
        assert_eq!(t, vec!["0.4", "0.6", "0.8"]);
        assert_eq!(ticks(-7.0, 23.0, 3), vec![0.0, 10.0, 20.0]);
        assert_eq!(tick_label(0.6000000000000001), "0.6");
        assert_eq!(tick_label(-3.0), "-3");
        let items: Vec<String> = ["a -> b", "c -> d", "e -> f"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            wrap_list("extra:", &items, 16),
            vec!["extra: a -> b,", "    c -> d,", "    e -> f"]
        );
    }
}

//! Issue 12, figures a journal takes: what can be checked in the files `workloop table3` and
//! `workloop curves` write. The PNG's pixel size and its pHYs chunk (300 dpi at the stated
//! print width), anti-aliasing (intermediate grey levels, not only the palette), the SVG's
//! size in points and every text at 8 pt or more at that size, Unicode labels and SI-prefixed
//! units in the SVG text, Fig 3's panel letters down the columns and its cycle marks (one per
//! simulated cycle in each panel, counted against table3.h5), Fig 4's direction arrows (3 per
//! loop) and stimulation marks (one on, one off per loop, and the legend's two). Each figure's
//! PDF: `%PDF`, one page of the SVG's size in points, DejaVu Sans and DejaVu Sans Bold (the
//! panel letters, bold in the SVG) embedded, its Unicode labels as text, and every word of it
//! inside its own panel, so that no tick label is clipped (pdfinfo, pdffonts and pdftotext
//! from poppler-utils). The legends of `curves` and `fit` cover no data, and a log axis over
//! few decades has minor ticks.

use std::collections::BTreeSet;
use std::path::Path;

mod common;
use common::{example, run, text};

/// A pHYs chunk: x and y pixels per unit, the unit (1: metre).
type Phys = (u32, u32, u8);

/// One SVG text: its content, font size in points, fill colour and whether it is bold.
type SvgText = (String, f64, String, bool);

/// The PNG's (width, height) from IHDR and its pHYs chunk.
fn png_header(path: &Path) -> ((u32, u32), Option<Phys>) {
    let b = std::fs::read(path).unwrap();
    assert!(b.starts_with(b"\x89PNG\r\n\x1a\n"), "{}", path.display());
    let be = |i: usize| u32::from_be_bytes(b[i..i + 4].try_into().unwrap());
    let (mut i, mut size, mut phys) = (8, (0, 0), None);
    while i + 8 <= b.len() {
        let len = be(i) as usize;
        let kind = &b[i + 4..i + 8];
        let data = i + 8;
        match kind {
            b"IHDR" => size = (be(data), be(data + 4)),
            b"pHYs" => phys = Some((be(data), be(data + 4), b[data + 8])),
            b"IDAT" => break,
            _ => {}
        }
        i = data + len + 4;
    }
    (size, phys)
}

/// The SVG's size in points, its user units per point, and every text with its font size
/// in points.
fn svg_texts(svg: &str) -> ((f64, f64), Vec<SvgText>) {
    let head = &svg[..svg.find('>').unwrap()];
    let attr = |s: &str, name: &str| -> String {
        let k = format!("{name}=\"");
        let i = s.find(&k).unwrap_or_else(|| panic!("{name} in {s}")) + k.len();
        s[i..i + s[i..].find('"').unwrap()].to_string()
    };
    let w = attr(head, "width");
    let h = attr(head, "height");
    assert!(w.ends_with("pt") && h.ends_with("pt"), "{head}");
    let (w, h): (f64, f64) = (
        w.trim_end_matches("pt").parse().unwrap(),
        h.trim_end_matches("pt").parse().unwrap(),
    );
    let vb: Vec<f64> = attr(head, "viewBox")
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    let per_pt = vb[2] / w;
    assert!((vb[3] / h - per_pt).abs() < 1e-9, "{head}");
    let mut out = Vec::new();
    for part in svg.split("<text ").skip(1) {
        let tag = &part[..part.find('>').unwrap()];
        let size: f64 = attr(tag, "font-size").parse().unwrap();
        let body = part[part.find('>').unwrap() + 1..part.find("</text>").unwrap()].trim();
        let bold = tag.contains("font-weight=\"bold\"");
        out.push((body.to_string(), size / per_pt, attr(tag, "fill"), bold));
    }
    ((w, h), out)
}

fn check_png(path: &Path, width_pt: f64) {
    let ((w, h), phys) = png_header(path);
    let want = (width_pt / 72.0 * 300.0).round() as u32;
    assert_eq!(w, want, "{}: {w} x {h}", path.display());
    // 300 dpi = 11811 pixels per metre, unit 1 (metre).
    assert_eq!(phys, Some((11811, 11811, 1)), "{}", path.display());
    let img = image::open(path).unwrap().to_rgb8();
    let colours: BTreeSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    // Anti-aliased: far more colours than the six of the palette and white.
    assert!(
        colours.len() > 200,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
    eprintln!(
        "{}: {w} x {h} px, {:.1} x {:.1} mm at 300 dpi, {} colours",
        path.display(),
        f64::from(w) / 300.0 * 25.4,
        f64::from(h) / 300.0 * 25.4,
        colours.len()
    );
    check_png_is_the_pdf(path);
}

/// The PNG shows what the PDF beside it shows: poppler's 300 dpi rendering of the PDF and
/// the PNG differ strongly (by more than half the range, averaged over the channels) in
/// fewer than 1% of the pixels. Measured on Fig 4: 0.4% (anti-aliasing at edges); a PNG drawn
/// by another renderer than the PDF's source (plotters' bitmap backend, as before) differed in
/// 2.7%, with its combining dot of ε̇₀ on the subscript.
fn check_png_is_the_pdf(png: &Path) {
    let pdf = png.with_extension("pdf");
    let dir = tempfile::tempdir().unwrap();
    let prefix = dir.path().join("page");
    poppler(
        "pdftoppm",
        &["-r", "300", "-png", "-singlefile"],
        &pdf,
        &[prefix.to_str().unwrap()],
    );
    let a = image::open(png).unwrap().to_rgb8();
    let b = image::open(prefix.with_extension("png")).unwrap().to_rgb8();
    // poppler rounds a fractional page size in pixels up, the PNG to the nearest.
    let (w, h) = (a.width().min(b.width()), a.height().min(b.height()));
    assert!(
        a.width().abs_diff(b.width()) <= 1 && a.height().abs_diff(b.height()) <= 1,
        "{}: {:?} against the PDF's {:?}",
        png.display(),
        a.dimensions(),
        b.dimensions()
    );
    let mut differ = 0u32;
    for y in 0..h {
        for x in 0..w {
            let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
            let d: u32 = (0..3).map(|i| u32::from(p[i].abs_diff(q[i]))).sum();
            differ += u32::from(d > 3 * 127);
        }
    }
    let frac = f64::from(differ) / f64::from(w * h);
    eprintln!(
        "{}: {:.2}% of pixels differ from the PDF's",
        png.display(),
        100.0 * frac
    );
    assert!(frac < 0.01, "{}: {frac}", png.display());
}

/// Runs a poppler tool on `path` (then `after`) and returns its stdout.
fn poppler(tool: &str, args: &[&str], path: &Path, after: &[&str]) -> String {
    let o = std::process::Command::new(tool)
        .args(args)
        .arg(path)
        .args(after)
        .output()
        .unwrap_or_else(|e| panic!("{tool} (poppler-utils, scripts/install-deps): {e}"));
    assert!(
        o.status.success(),
        "{tool} {}: {}",
        path.display(),
        text(&o.stderr)
    );
    text(&o.stdout)
}

/// The PDF beside an SVG of `size` points: a PDF, one page of that size, the shipped font
/// embedded, and every one of `labels` in its text (compared without white space: pdftotext
/// places spaces and line breaks by the glyphs' positions).
fn check_pdf(path: &Path, size: (f64, f64), labels: &[&str]) {
    let b = std::fs::read(path).unwrap();
    assert!(b.starts_with(b"%PDF-"), "{}", path.display());
    let info = poppler("pdfinfo", &[], path, &[]);
    assert!(info.contains("Pages:           1"), "{info}");
    let want = format!("Page size:       {} x {} pts", size.0, size.1);
    assert!(
        info.contains(&want),
        "{}: want {want:?} in {info}",
        path.display()
    );
    let fonts = poppler("pdffonts", &[], path, &[]);
    // The regular face (every text) and the bold one (the panel letters), each "emb sub
    // uni": embedded, subset, with a Unicode map.
    for face in ["DejaVuSans ", "DejaVuSans-Bold "] {
        let line = fonts
            .lines()
            .find(|l| l.contains(&format!("+{face}")))
            .unwrap_or_else(|| panic!("{}: no {face:?} in {fonts}", path.display()));
        assert!(line.contains("yes yes yes"), "{line}");
    }
    let words = |s: &str| s.split_whitespace().collect::<String>();
    let body = words(&poppler(
        "pdftotext",
        &["-raw", "-enc", "UTF-8"],
        path,
        &["-"],
    ));
    for l in labels {
        assert!(
            body.contains(&words(l)),
            "{}: no {l:?} in the text",
            path.display()
        );
    }
    eprintln!(
        "{}: {} x {} pt, DejaVu Sans and DejaVu Sans Bold embedded",
        path.display(),
        size.0,
        size.1
    );
}

/// Every word of the PDF (`pdftotext -bbox`: its glyphs' box in points) lies inside the
/// panel of the `cols` x `rows` grid its centre is in: no tick label, title or axis label is
/// clipped at the page's edge or runs into the next panel. Returns how many words.
fn check_words_inside(path: &Path, cols: usize, rows: usize) -> usize {
    let html = poppler("pdftotext", &["-bbox", "-enc", "UTF-8"], path, &["-"]);
    let num = |tag: &str, name: &str| -> f64 {
        let k = format!("{name}=\"");
        let i = tag.find(&k).unwrap_or_else(|| panic!("{name} in {tag}")) + k.len();
        tag[i..i + tag[i..].find('"').unwrap()].parse().unwrap()
    };
    let page = &html[html.find("<page ").unwrap()..];
    let page = &page[..page.find('>').unwrap()];
    let (w, h) = (num(page, "width"), num(page, "height"));
    let (pw, ph) = (w / cols as f64, h / rows as f64);
    let mut n = 0;
    for part in html.split("<word ").skip(1) {
        let tag = &part[..part.find('>').unwrap()];
        let word = &part[part.find('>').unwrap() + 1..part.find("</word>").unwrap()];
        let (x0, y0, x1, y1) = (
            num(tag, "xMin"),
            num(tag, "yMin"),
            num(tag, "xMax"),
            num(tag, "yMax"),
        );
        let c = (((x0 + x1) / 2.0 / pw).floor() as usize).min(cols - 1);
        let r = (((y0 + y1) / 2.0 / ph).floor() as usize).min(rows - 1);
        let tol = 0.01;
        assert!(
            x0 >= c as f64 * pw - tol
                && x1 <= (c + 1) as f64 * pw + tol
                && y0 >= r as f64 * ph - tol
                && y1 <= (r + 1) as f64 * ph + tol,
            "{}: {word:?} at x {x0:.1} ... {x1:.1}, y {y0:.1} ... {y1:.1} pt runs out of its panel ({c}, {r}) of {pw:.1} x {ph:.1} pt",
            path.display()
        );
        n += 1;
    }
    eprintln!("{}: {n} words, each inside its panel", path.display());
    n
}

/// The SVG's legend boxes (white, 85% opaque) as (x0, y0, x1, y1) in user units.
fn legend_boxes(svg: &str) -> Vec<(f64, f64, f64, f64)> {
    let num = |tag: &str, name: &str| -> f64 {
        let k = format!(" {name}=\"");
        let i = tag.find(&k).unwrap_or_else(|| panic!("{name} in {tag}")) + k.len();
        tag[i..i + tag[i..].find('"').unwrap()].parse().unwrap()
    };
    svg.split("<rect ")
        .skip(1)
        .map(|p| format!(" {}", &p[..p.find('>').unwrap()]))
        .filter(|t| t.contains("opacity=\"0.85\" fill=\"#FFFFFF\""))
        .map(|t| {
            let (x, y) = (num(&t, "x"), num(&t, "y"));
            (x, y, x + num(&t, "width"), y + num(&t, "height"))
        })
        .collect()
}

/// The centres of the crosses (two crossing lines each) drawn in `colour`.
fn crosses(svg: &str, colour: &str) -> Vec<(f64, f64)> {
    let num = |tag: &str, name: &str| -> f64 {
        let k = format!(" {name}=\"");
        let i = tag.find(&k).unwrap_or_else(|| panic!("{name} in {tag}")) + k.len();
        tag[i..i + tag[i..].find('"').unwrap()].parse().unwrap()
    };
    let lines: Vec<(f64, f64)> = svg
        .split("<line ")
        .skip(1)
        .map(|p| &p[..p.find('>').unwrap()])
        .filter(|t| t.contains(&format!("stroke=\"{colour}\"")))
        .map(|t| {
            (
                (num(t, "x1") + num(t, "x2")) / 2.0,
                (num(t, "y1") + num(t, "y2")) / 2.0,
            )
        })
        .collect();
    // A cross is two lines with the same centre, one after the other.
    lines.chunks(2).map(|c| c[0]).collect()
}

#[test]
fn table3_figures_are_print_ready() {
    let d = tempfile::tempdir().unwrap();
    let o = run(d.path(), &["table3", "-o", "t3"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let dir = d.path().join("t3");

    // Fig 3: 180 mm (510 pt) wide.
    check_png(&dir.join("fig3.png"), 510.0);
    check_png(&dir.join("fig4.png"), 510.0);
    let svg3 = std::fs::read_to_string(dir.join("fig3.svg")).unwrap();
    let (size3, texts) = svg_texts(&svg3);
    assert_eq!(size3.0, 510.0);
    check_pdf(
        &dir.join("fig3.pdf"),
        size3,
        &[
            "A  λ = 1",
            "J  λ = 10",
            "B  λ = 1",
            "force Fₘ (mN)",
            "power Fₘẋ (µW)",
            "velocity vₘ (mm s⁻¹)",
        ],
    );
    let smallest = texts.iter().map(|t| t.1).fold(f64::INFINITY, f64::min);
    assert!(smallest >= 8.0, "smallest text {smallest} pt");
    // Panel letters down the columns, in bold (and nothing else bold): row by row they are
    // A F, B G, ..., E J, each before its panel's title.
    let bold: Vec<&str> = texts.iter().filter(|t| t.3).map(|t| t.0.as_str()).collect();
    assert_eq!(bold, ["A", "F", "B", "G", "C", "H", "D", "I", "E", "J"]);
    let headings: Vec<String> = texts
        .windows(2)
        .filter(|w| w[0].3)
        .map(|w| format!("{}  {}", w[0].0, w[1].0))
        .collect();
    assert_eq!(
        headings,
        [
            "A  λ = 1",
            "F  λ = 10",
            "B  λ = 1",
            "G  λ = 10",
            "C  λ = 1",
            "H  λ = 10",
            "D  λ = 1",
            "I  λ = 10",
            "E  λ = 1",
            "J  λ = 10"
        ]
    );
    check_words_inside(&dir.join("fig3.pdf"), 2, 5);
    for label in [
        "force Fₘ (mN)",
        "length lₘ (mm)",
        "velocity vₘ (mm s⁻¹)",
        "power Fₘẋ (µW)",
        "power Fₘẋ (mW)",
        "time (s)",
        "excitation, activation",
    ] {
        assert!(texts.iter().any(|t| t.0 == label), "no label {label:?}");
    }
    assert!(
        !svg3.contains("(1)") && !svg3.contains("e-5"),
        "unscaled units"
    );
    // Cycle marks: the numbers 0..n-1 of the n cycles simulated, in each of the 10 panels
    // (the two runs of Fig 3, u_max = 1, f = 1 Hz, eps0 = 5, have the same n).
    let h5 = dir.join("table3.h5");
    let f = hdf5::File::open(&h5).unwrap();
    let t = f.group("table3").unwrap();
    let col = |k: &str| t.dataset(k).unwrap().read_raw::<f64>().unwrap();
    let (u, fr, e0) = (
        col("excitation.u_max"),
        col("excitation.frequency"),
        col("muscle.strain_rate_max"),
    );
    let cycles: Vec<i64> = t.dataset("cycles").unwrap().read_raw().unwrap();
    let n: BTreeSet<i64> = (0..u.len())
        .filter(|&i| u[i] == 1.0 && fr[i] == 1.0 && e0[i] == 5.0)
        .map(|i| cycles[i])
        .collect();
    assert_eq!(n.len(), 1, "{n:?}");
    let n = *n.iter().next().unwrap();
    let marks: Vec<&str> = texts
        .iter()
        .filter(|t| t.2 == "#A0A0A0")
        .map(|t| t.0.as_str())
        .collect();
    assert_eq!(marks.len() as i64, 10 * n, "{marks:?}");
    let want: Vec<String> = (0..n).map(|c| c.to_string()).collect();
    assert_eq!(marks[..n as usize], want[..]);

    // Fig 4: arrows (filled triangles), stimulation marks (circles), Unicode labels.
    let svg4 = std::fs::read_to_string(dir.join("fig4.svg")).unwrap();
    let (size4, texts4) = svg_texts(&svg4);
    check_pdf(
        &dir.join("fig4.pdf"),
        size4,
        &[
            "A  uₘₐₓ = 0.1, λ = 1",
            "f = 2 Hz, ε̇₀ = 10 s⁻¹",
            "stimulation on",
            "force Fₘ/F₀",
        ],
    );
    assert!(texts4.iter().all(|t| t.1 >= 8.0));
    let bold: Vec<&str> = texts4
        .iter()
        .filter(|t| t.3)
        .map(|t| t.0.as_str())
        .collect();
    assert_eq!(bold, ["A", "B", "C", "D"]);
    check_words_inside(&dir.join("fig4.pdf"), 2, 2);
    assert_eq!(
        svg4.matches("<polygon").count(),
        16 * 3,
        "3 arrows per loop"
    );
    assert_eq!(
        svg4.matches("<circle").count(),
        16 * 2 + 2,
        "on and off per loop"
    );
    for label in [
        "length lₘ/l₀",
        "force Fₘ/F₀",
        "uₘₐₓ = 0.1, λ = 1",
        "f = 2 Hz, ε̇₀ = 10 s⁻¹",
        "stimulation on",
        "stimulation off",
    ] {
        assert!(texts4.iter().any(|t| t.0 == label), "no label {label:?}");
    }
}

#[test]
fn curves_figure_is_print_ready() {
    let d = tempfile::tempdir().unwrap();
    let o = run(
        d.path(),
        &["curves", example().to_str().unwrap(), "-o", "curves"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    check_png(&d.path().join("curves.png"), 510.0);
    let svg = std::fs::read_to_string(d.path().join("curves.svg")).unwrap();
    let (size, texts) = svg_texts(&svg);
    check_pdf(
        &d.path().join("curves.pdf"),
        size,
        &["velocity vₘ/(l₀ε̇₀)", "length lₘ/l₀", "force F/F₀"],
    );
    assert!(texts.iter().all(|t| t.1 >= 8.0));
    for label in ["velocity vₘ/(l₀ε̇₀)", "length lₘ/l₀", "force F/F₀"] {
        assert!(texts.iter().any(|t| t.0 == label), "no label {label:?}");
    }
    let bold: Vec<&str> = texts.iter().filter(|t| t.3).map(|t| t.0.as_str()).collect();
    assert_eq!(bold, ["A", "B", "C"]);
}

/// Issue 12: the shipped data on the curves plot. With the default curves, run from a
/// directory without `data/` (the data are embedded): panel B carries the 24 Tomalka 2017
/// points and panel C the 27 Stephenson & Williams 1982 points, as filled circles with a
/// legend entry naming the source, and panel A the 61 points on the Hill and Katz relations
/// the default force-velocity curve was fitted to, as open circles labelled a relation (not
/// data). With the active curve changed, only A's and C's points remain.
#[test]
fn curves_figure_shows_the_fitted_data() {
    let d = tempfile::tempdir().unwrap();
    let o = run(d.path(), &["curves", "-o", "curves"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let svg = std::fs::read_to_string(d.path().join("curves.svg")).unwrap();
    let (size, texts) = svg_texts(&svg);
    assert_eq!(size.0, 510.0);
    let labels: Vec<&str> = texts.iter().map(|t| t.0.as_str()).collect();
    assert!(labels.contains(&"data: Tomalka 2017"), "{labels:?}");
    assert!(labels.contains(&"data: Stephenson 1982"), "{labels:?}");
    assert!(labels.contains(&"relation: Hill, Katz"), "{labels:?}");
    // 61 + 24 + 27 points and the three legend marks; the relation's open.
    assert_eq!(svg.matches("<circle").count(), 61 + 24 + 27 + 3);
    let open = svg
        .split("<circle ")
        .skip(1)
        .filter(|c| c[..c.find('>').unwrap()].contains("fill=\"none\""))
        .count();
    assert_eq!(
        open,
        61 + 1,
        "the relation's points and its legend mark are open"
    );
    check_pdf(
        &d.path().join("curves.pdf"),
        size,
        &[
            "data: Tomalka 2017",
            "data: Stephenson 1982",
            "relation: Hill, Katz",
        ],
    );
    // Panel C's last x tick (1.8) was clipped at the page's right edge.
    check_words_inside(&d.path().join("curves.pdf"), 3, 1);
    // Each legend covers no data: the only dots inside a legend box are its own marks (one
    // in each of A, B and C).
    let boxes = legend_boxes(&svg);
    assert_eq!(boxes.len(), 3);
    let dots: Vec<(f64, f64)> = svg
        .split("<circle ")
        .skip(1)
        .map(|p| {
            let t = format!(" {}", &p[..p.find('>').unwrap()]);
            let v = |n: &str| -> f64 {
                let k = format!(" {n}=\"");
                let i = t.find(&k).unwrap() + k.len();
                t[i..i + t[i..].find('"').unwrap()].parse().unwrap()
            };
            (v("cx"), v("cy"))
        })
        .collect();
    let inside = |p: &(f64, f64)| {
        boxes
            .iter()
            .any(|b| p.0 >= b.0 && p.0 <= b.2 && p.1 >= b.1 && p.1 <= b.3)
    };
    assert_eq!(dots.iter().filter(|p| inside(p)).count(), 3);

    let o = run(
        d.path(),
        &[
            "curves",
            "--set",
            "curves.active_force_length.l_min=0.45",
            "-o",
            "changed",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let svg = std::fs::read_to_string(d.path().join("changed.svg")).unwrap();
    let (_, texts) = svg_texts(&svg);
    let labels: Vec<&str> = texts.iter().map(|t| t.0.as_str()).collect();
    assert!(!labels.contains(&"data: Tomalka 2017"), "{labels:?}");
    assert!(labels.contains(&"data: Stephenson 1982"), "{labels:?}");
    assert_eq!(svg.matches("<circle").count(), 61 + 27 + 2);
}

/// The PDF is claimed with the PNG and SVG, before any work: an existing `fig4.pdf` makes
/// `table3` refuse with one line, exit 2, and leave the directory as it was.
#[test]
fn an_existing_pdf_is_refused_before_any_work() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("t3");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("fig4.pdf"), "old").unwrap();
    let o = run(d.path(), &["table3", "-o", "t3"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.starts_with("workloop: ") && err.contains("fig4.pdf"),
        "{err}"
    );
    let entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(entries, ["fig4.pdf"]);
    assert_eq!(std::fs::read(dir.join("fig4.pdf")).unwrap(), b"old");
}

/// Issue 12: the `fit` figure's legend covers no data. For each shipped force-length data
/// set, the legend box holds exactly its own two crosses (the data's grey one and the control
/// points' red one): no data point and no control point lies under it. And no text of the
/// figure runs out of the page.
#[test]
fn fit_figure_legend_covers_no_data() {
    let d = tempfile::tempdir().unwrap();
    for (curve, file, n) in [
        (
            "active-force-length",
            "active_force_length_tomalka_2017.csv",
            24,
        ),
        (
            "passive-force-length",
            "passive_force_length_stephenson_williams_1982.csv",
            27,
        ),
    ] {
        let data = common::repo(&format!("data/{file}"));
        let o = run(
            d.path(),
            &["fit", "--curve", curve, data.to_str().unwrap(), "-o", curve],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let svg = std::fs::read_to_string(d.path().join(format!("{curve}.svg"))).unwrap();
        let boxes = legend_boxes(&svg);
        assert_eq!(boxes.len(), 1, "{curve}");
        let b = boxes[0];
        let inside = |p: &(f64, f64)| p.0 >= b.0 && p.0 <= b.2 && p.1 >= b.1 && p.1 <= b.3;
        // Palette 4 (data) and 1 (control points).
        let grey = crosses(&svg, "#969696");
        let red = crosses(&svg, "#C81E1E");
        assert_eq!(grey.len(), n + 1, "{curve}: the data and the legend's mark");
        assert!(
            red.len() >= 3,
            "{curve}: control points and the legend's mark"
        );
        assert_eq!(
            grey.iter().filter(|p| inside(p)).count(),
            1,
            "{curve}: {b:?}"
        );
        assert_eq!(
            red.iter().filter(|p| inside(p)).count(),
            1,
            "{curve}: {b:?}"
        );
        check_words_inside(&d.path().join(format!("{curve}.pdf")), 1, 1);
    }
}

/// Issue 12: a log axis that spans few decades has minor ticks at 2 ... 9 times each decade,
/// those at 2 and 5 labelled (as plain numbers, the decades as 10ⁿ); one that spans many has
/// its decades only. The work-precision figure's axes: x from 3 to 40 (padded to 1.5 ...
/// 80), y from 1e-10 to 1e-4 (padded to 5e-11 ... 2e-4).
#[test]
fn log_axes_have_minor_ticks_where_they_span_few_decades() {
    use workloop::io::plot::{save, Figure, Mark, Panel, Series};
    let d = tempfile::tempdir().unwrap();
    let points: Vec<(f64, f64)> = (0..7)
        .map(|i| {
            let t = f64::from(i) / 6.0;
            (3.0 * (40.0f64 / 3.0).powf(t), 1e-4 * 1e-6f64.powf(t))
        })
        .collect();
    let panel = Panel {
        letter: "A".into(),
        title: "log-log".into(),
        x_label: "time per simulation (ms)".into(),
        y_label: "relative error".into(),
        series: vec![Series {
            label: "BDF".into(),
            points,
            mark: Mark::LinePoints,
            ..Default::default()
        }],
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    let stem = d.path().join("log");
    save(
        &Figure {
            panels: vec![panel],
            cols: 1,
            panel_size: (255, 200),
        },
        &stem,
        false,
    )
    .unwrap();
    let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
    let (_, texts) = svg_texts(&svg);
    let labels: BTreeSet<&str> = texts.iter().map(|t| t.0.as_str()).collect();
    for l in ["2", "5", "10¹", "20", "50"] {
        assert!(labels.contains(l), "no x tick label {l:?} in {labels:?}");
    }
    for l in ["3", "4", "9", "30", "80"] {
        assert!(!labels.contains(l), "minor tick {l:?} labelled: {labels:?}");
    }
    // The y axis' seven decades, without minor ticks.
    for e in ["10⁻¹⁰", "10⁻⁸", "10⁻⁶", "10⁻⁴"] {
        assert!(labels.contains(e), "no y tick label {e:?} in {labels:?}");
    }
    // Grid lines at every tick: vertical ones at 2 ... 9, 10, 20 ... 80 (16); horizontal
    // ones at the decades 1e-10 ... 1e-4 only (7).
    let grid: Vec<&str> = svg
        .split("<line ")
        .skip(1)
        .map(|p| &p[..p.find('>').unwrap()])
        .filter(|t| t.contains("stroke=\"#EBEBEB\""))
        .collect();
    let attr = |t: &str, n: &str| -> String {
        let k = format!(" {n}=\"");
        let i = t.find(&k).unwrap() + k.len();
        t[i..i + t[i..].find('"').unwrap()].to_string()
    };
    let vertical = grid
        .iter()
        .filter(|t| attr(t, "x1") == attr(t, "x2"))
        .count();
    let horizontal = grid
        .iter()
        .filter(|t| attr(t, "y1") == attr(t, "y2"))
        .count();
    assert_eq!((vertical, horizontal), (16, 7), "{grid:?}");
    check_words_inside(&stem.with_extension("pdf"), 1, 1);
}

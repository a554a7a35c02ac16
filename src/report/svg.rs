//! The SVG a report inlines, through a strict allow-list: named SVG elements and attributes
//! only — no script, no event handler, no `foreignObject`, no `style` element, no `image` —
//! and a reference (`href`, `xlink:href`, `url(…)` in a value or in a `style`) only to a
//! fragment of the same document. A file that holds anything else is not inlined:
//! [`sanitize`] names the first thing it refused. What passes is written anew from the
//! parsed tree, every text and value escaped, so that nothing of the file's own markup
//! reaches the page.

use std::fmt::Write as _;

const SVG_NS: &str = "http://www.w3.org/2000/svg";
const XLINK_NS: &str = "http://www.w3.org/1999/xlink";

/// The elements a figure may hold: what `plotters` draws, and the static drawing elements
/// of SVG around them.
const ELEMENTS: &[&str] = &[
    "svg",
    "g",
    "defs",
    "title",
    "desc",
    "rect",
    "circle",
    "ellipse",
    "line",
    "polyline",
    "polygon",
    "path",
    "text",
    "tspan",
    "clipPath",
    "linearGradient",
    "radialGradient",
    "stop",
    "use",
];

/// The attributes a figure's elements may carry: geometry and presentation.
const ATTRIBUTES: &[&str] = &[
    "width",
    "height",
    "viewBox",
    "preserveAspectRatio",
    "version",
    "x",
    "y",
    "x1",
    "y1",
    "x2",
    "y2",
    "cx",
    "cy",
    "r",
    "rx",
    "ry",
    "fx",
    "fy",
    "dx",
    "dy",
    "d",
    "points",
    "transform",
    "fill",
    "fill-opacity",
    "fill-rule",
    "stroke",
    "stroke-width",
    "stroke-opacity",
    "stroke-dasharray",
    "stroke-dashoffset",
    "stroke-linecap",
    "stroke-linejoin",
    "stroke-miterlimit",
    "opacity",
    "font-family",
    "font-size",
    "font-weight",
    "font-style",
    "text-anchor",
    "dominant-baseline",
    "alignment-baseline",
    "letter-spacing",
    "clip-path",
    "clip-rule",
    "clipPathUnits",
    "id",
    "class",
    "offset",
    "stop-color",
    "stop-opacity",
    "gradientUnits",
    "gradientTransform",
    "style",
    "href",
];

/// The most elements and attributes one figure may have (a plotters figure of a large map
/// has some 10⁵).
const NODES_LIMIT: u32 = 2_000_000;

/// `text` (an SVG document) as inline SVG for an HTML page, or what it holds that the
/// allow-list refuses.
pub fn sanitize(text: &str) -> Result<String, String> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: false,
        nodes_limit: NODES_LIMIT,
    };
    let doc = roxmltree::Document::parse_with_options(text, options)
        .map_err(|e| format!("not well-formed SVG ({e})"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "svg" {
        return Err(format!(
            "its root element is {}, not svg",
            root.tag_name().name()
        ));
    }
    let mut out = String::with_capacity(text.len());
    element(root, &mut out, true)?;
    Ok(out)
}

fn element(node: roxmltree::Node, out: &mut String, root: bool) -> Result<(), String> {
    let tag = node.tag_name();
    let name = tag.name();
    if tag.namespace() != Some(SVG_NS) || !ELEMENTS.contains(&name) {
        return Err(format!("element {}", qualified(tag.namespace(), name)));
    }
    let _ = write!(out, "<{name}");
    if root {
        let _ = write!(out, " xmlns=\"{SVG_NS}\"");
    }
    for a in node.attributes() {
        let aname = a.name();
        let allowed = match a.namespace() {
            None => ATTRIBUTES.contains(&aname),
            Some(XLINK_NS) => aname == "href",
            Some(_) => false,
        };
        if !allowed {
            return Err(format!(
                "attribute {} on {name}",
                qualified(a.namespace(), aname)
            ));
        }
        let value = a.value();
        // A refusal names what was refused, never the value itself (the page shows it).
        if aname == "href" && !value.trim_start().starts_with('#') {
            return Err(format!("href on {name} to outside the figure"));
        }
        if aname == "style" {
            style(value).map_err(|why| format!("style on {name}: {why}"))?;
        }
        references(value).map_err(|why| format!("{aname} on {name}: {why}"))?;
        let _ = write!(out, " {aname}=\"{}\"", super::escape(value));
    }
    let children: Vec<roxmltree::Node> = node
        .children()
        .filter(|c| c.is_element() || c.is_text())
        .collect();
    if children.is_empty() {
        out.push_str("/>");
        return Ok(());
    }
    out.push('>');
    for c in children {
        if c.is_element() {
            element(c, out, false)?;
        } else if let Some(t) = c.text() {
            out.push_str(&super::escape(t));
        }
    }
    let _ = write!(out, "</{name}>");
    Ok(())
}

fn qualified(namespace: Option<&str>, name: &str) -> String {
    match namespace {
        Some(SVG_NS) | None => name.to_string(),
        Some(XLINK_NS) => format!("xlink:{name}"),
        Some(ns) => format!("{{{ns}}}{name}"),
    }
}

/// Every `url(…)` of a value names a fragment of the figure (`url(#clip)`), and no value
/// names a script.
fn references(value: &str) -> Result<(), String> {
    let lower = value.to_ascii_lowercase();
    if lower.contains("javascript:") || lower.contains("vbscript:") {
        return Err("a script URL".into());
    }
    let mut rest = lower.as_str();
    while let Some(at) = rest.find("url(") {
        let inner = rest[at + 4..].trim_start_matches([' ', '\t', '\n', '\r', '"', '\'']);
        if !inner.starts_with('#') {
            return Err("a url(…) outside the figure".into());
        }
        rest = &rest[at + 4..];
    }
    Ok(())
}

/// A `style` attribute: `property: value` declarations of allowed presentation properties
/// only, with no at-rule, escape or comment that could hide another.
fn style(value: &str) -> Result<(), String> {
    if value.contains(['@', '\\', '<', '>']) || value.contains("/*") {
        return Err("an at-rule, escape, comment or markup".into());
    }
    for declaration in value.split(';').map(str::trim).filter(|d| !d.is_empty()) {
        let (property, _) = declaration
            .split_once(':')
            .ok_or_else(|| "a part that is not a declaration".to_string())?;
        let property = property.trim();
        if property == "style" || property == "href" || !ATTRIBUTES.contains(&property) {
            return Err(format!("property {property}"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLAIN: &str = r##"<?xml version="1.0"?>
<svg width="10" height="10" viewBox="0 0 10 10" xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink">
<defs><clipPath id="c"><rect x="0" y="0" width="5" height="5"/></clipPath></defs>
<rect x="0" y="0" width="10" height="10" fill="#FFFFFF" stroke="none" clip-path="url(#c)"/>
<text x="1" y="2" style="fill: #000; font-size: 3px">a &lt; b &amp; "c"</text>
<use xlink:href="#c"/>
</svg>"##;

    #[test]
    fn a_plain_figure_passes_written_anew() {
        let out = sanitize(PLAIN).unwrap();
        assert!(
            out.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\""),
            "{out}"
        );
        assert!(out.contains("<rect x=\"0\" y=\"0\" width=\"5\" height=\"5\"/>"));
        assert!(out.contains("clip-path=\"url(#c)\""));
        assert!(out.contains("a &lt; b &amp; &quot;c&quot;"), "{out}");
        assert!(out.contains("<use href=\"#c\"/>"), "{out}");
        assert!(!out.contains("<?xml"));
    }

    #[test]
    fn anything_that_could_run_or_load_is_refused_and_named() {
        let with = |inner: &str| PLAIN.replace("<use xlink:href=\"#c\"/>", inner);
        for (inner, named) in [
            ("<script>alert(1)</script>", "element script"),
            ("<SCRIPT>alert(1)</SCRIPT>", "element SCRIPT"),
            ("<rect onload=\"alert(1)\"/>", "attribute onload on rect"),
            ("<rect onLoad=\"alert(1)\"/>", "attribute onLoad on rect"),
            (
                "<foreignObject><iframe src=\"https://example.org/\"/></foreignObject>",
                "element foreignObject",
            ),
            (
                "<image href=\"https://example.org/a.png\"/>",
                "element image",
            ),
            (
                "<use href=\"https://example.org/s.svg#x\"/>",
                "href on use to outside",
            ),
            (
                "<use xlink:href=\"data:image/svg+xml,x\"/>",
                "href on use to outside",
            ),
            ("<a href=\"#c\"><rect/></a>", "element a"),
            (
                "<style>@import url(https://example.org/x.css);</style>",
                "element style",
            ),
            ("<rect fill=\"url(https://example.org/p.svg#g)\"/>", "fill"),
            (
                "<rect fill=\"URL( 'https://example.org/p.svg#g')\"/>",
                "fill",
            ),
            (
                "<rect style=\"fill: url(https://example.org/x)\"/>",
                "style",
            ),
            (
                "<rect style=\"background-image: url(#x)\"/>",
                "property background-image",
            ),
            ("<rect style=\"fill:red;@import 'x'\"/>", "at-rule"),
            ("<rect style=\"fill:\\75rl(x)\"/>", "escape"),
            ("<rect class=\"javascript:x\"/>", "a script URL"),
            (
                "<x:script xmlns:x=\"http://www.w3.org/2000/svg\">1</x:script>",
                "element script",
            ),
            (
                "<h:script xmlns:h=\"http://www.w3.org/1999/xhtml\">1</h:script>",
                "element {http://www.w3.org/1999/xhtml}script",
            ),
            (
                "<rect x:onload=\"1\" xmlns:x=\"urn:x\"/>",
                "attribute {urn:x}onload on rect",
            ),
            (
                "<set attributeName=\"href\" to=\"javascript:1\"/>",
                "element set",
            ),
            ("<animate attributeName=\"href\"/>", "element animate"),
        ] {
            let why = sanitize(&with(inner)).expect_err(inner);
            assert!(why.contains(named), "{inner}: {why}");
        }
        // A document type (entities that expand or load) and what is not SVG at all.
        let dtd = "<?xml version=\"1.0\"?><!DOCTYPE svg [<!ENTITY e SYSTEM \"file:///etc/passwd\">]><svg xmlns=\"http://www.w3.org/2000/svg\">&e;</svg>";
        assert!(sanitize(dtd).unwrap_err().contains("not well-formed"));
        assert!(
            sanitize("<html><script/></html>")
                .unwrap_err()
                .contains("root element is html")
        );
        assert!(
            sanitize("<svg><rect/></svg>")
                .unwrap_err()
                .contains("element svg"),
            "no namespace"
        );
        assert!(sanitize("not xml").is_err());
    }
}

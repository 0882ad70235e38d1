//! Text-level repairs applied to URDF files before urdf-rs parses them.
//!
//! Real URDF files contain constructs that urdf-rs 0.9 rejects although ROS tools accept
//! them. These functions fix them in the text, because after a failed parse there is no
//! tree left to repair.

/// Removes `<texture>` elements that have no `filename` attribute (found in a real iCub
/// file; urdf-rs requires the attribute). Returns the new text and how many were removed.
pub(crate) fn strip_textures_without_filename(input: &str) -> (String, usize) {
    let mut out = String::with_capacity(input.len());
    let mut rest = input;
    let mut removed = 0;
    while let Some(start) = find_tag(rest, "texture") {
        let after = &rest[start..];
        let Some(tag_end) = after.find('>') else {
            break;
        };
        let tag = &after[..=tag_end];
        if tag.contains("filename") {
            out.push_str(&rest[..start + tag_end + 1]);
            rest = &after[tag_end + 1..];
            continue;
        }
        out.push_str(&rest[..start]);
        removed += 1;
        if tag.ends_with("/>") {
            rest = &after[tag_end + 1..];
        } else if let Some(close) = after.find("</texture>") {
            rest = &after[close + "</texture>".len()..];
        } else {
            // An unclosed element: leave the rest alone and let the parser report it.
            out.push_str(after);
            rest = "";
        }
    }
    out.push_str(rest);
    (out, removed)
}

/// Replaces empty `<geometry></geometry>` blocks with a zero-size box, which the loader
/// then skips (the same repair rapier3d-urdf makes in its own `from_file`). Returns the new
/// text and how many were replaced.
pub(crate) fn fill_empty_geometry(input: &str) -> (String, usize) {
    const PLACEHOLDER: &str = "<box size=\"0 0 0\"/>";
    let mut out = String::with_capacity(input.len());
    let mut rest = input;
    let mut replaced = 0;
    while let Some(start) = find_tag(rest, "geometry") {
        let after = &rest[start..];
        let Some(tag_end) = after.find('>') else {
            break;
        };
        let tag = &after[..=tag_end];
        out.push_str(&rest[..start]);
        if tag.ends_with("/>") {
            out.push_str("<geometry>");
            out.push_str(PLACEHOLDER);
            out.push_str("</geometry>");
            replaced += 1;
            rest = &after[tag_end + 1..];
            continue;
        }
        let body_and_after = &after[tag_end + 1..];
        let Some(close) = body_and_after.find("</geometry>") else {
            out.push_str(after);
            rest = "";
            break;
        };
        let body = &body_and_after[..close];
        out.push_str(tag);
        if body.trim().is_empty() {
            out.push_str(PLACEHOLDER);
            replaced += 1;
        } else {
            out.push_str(body);
        }
        out.push_str("</geometry>");
        rest = &body_and_after[close + "</geometry>".len()..];
    }
    out.push_str(rest);
    (out, replaced)
}

/// The byte offset of the next `<name` opening tag (not a longer tag name such as
/// `<geometry_extra`), if any.
fn find_tag(text: &str, name: &str) -> Option<usize> {
    let needle = format!("<{name}");
    let mut offset = 0;
    while let Some(found) = text[offset..].find(&needle) {
        let start = offset + found;
        let next = text[start + needle.len()..].chars().next();
        if matches!(next, Some(c) if c.is_whitespace() || c == '/' || c == '>') {
            return Some(start);
        }
        offset = start + needle.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_only_textures_without_filename() {
        let text = r#"<material name="a"><texture/></material>
<material name="b"><texture filename="x.png"/></material>
<material name="c"><texture ></texture></material>"#;
        let (out, n) = strip_textures_without_filename(text);
        assert_eq!(n, 2);
        assert!(out.contains(r#"<texture filename="x.png"/>"#));
        assert_eq!(out.matches("<texture").count(), 1);
    }

    #[test]
    fn fills_empty_geometry_and_keeps_full_ones() {
        let text = "<geometry>  </geometry><geometry><sphere radius=\"1\"/></geometry><geometry/>";
        let (out, n) = fill_empty_geometry(text);
        assert_eq!(n, 2);
        assert_eq!(out.matches("<box size=\"0 0 0\"/>").count(), 2);
        assert!(out.contains("<sphere radius=\"1\"/>"));
    }

    #[test]
    fn find_tag_ignores_longer_names() {
        assert_eq!(find_tag("<textures/><texture/>", "texture"), Some(11));
    }
}

//! The part of an SRDF (MoveIt's semantic robot description) this crate uses:
//! the `<disable_collisions link1=".." link2=".." reason=".."/>` link pairs that
//! self-collision checks skip.
//!
//! Read with a real XML parser, so comments, CDATA, attribute order, either
//! quote, spaces around `=` and self-closing or paired tags all mean what XML
//! says they mean. Every other element (groups, group states, end effectors,
//! virtual joints) is left alone: nothing in this crate reads it.

use crate::error::{Error, Result};

/// One `<disable_collisions>` entry of an SRDF.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DisabledCollision {
    /// The `link1` attribute.
    pub link1: String,
    /// The `link2` attribute.
    pub link2: String,
    /// The `reason` attribute (the setup assistant writes `Adjacent`, `Never`,
    /// `Always`, `Default`), if present.
    pub reason: Option<String>,
}

fn parse_document(srdf: &str) -> std::result::Result<roxmltree::Document<'_>, roxmltree::Error> {
    let opts = roxmltree::ParsingOptions {
        // A `<!DOCTYPE robot>` line is valid XML and harmless (roxmltree bounds
        // entity expansion); the default would reject it.
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    roxmltree::Document::parse_with_options(srdf, opts)
}

/// The `disable_collisions` elements, wherever they are in the document (the
/// string scanner this replaces took them at any depth too), in document order.
fn disable_collisions<'a, 'input>(
    doc: &'a roxmltree::Document<'input>,
) -> impl Iterator<Item = roxmltree::Node<'a, 'input>> {
    doc.descendants()
        .filter(|n| n.is_element() && n.tag_name().name() == "disable_collisions")
}

/// Parses the `disable_collisions` entries of an SRDF, in document order.
///
/// # Errors
/// [`Error::MalformedSrdf`], with the line and column, when the text is not
/// well-formed XML, its root element is not `<robot>`, or a
/// `disable_collisions` lacks `link1` or `link2` (such an entry would silently
/// leave a pair checked that its author meant to skip).
pub fn parse_disabled_collisions(srdf: &str) -> Result<Vec<DisabledCollision>> {
    let doc = parse_document(srdf).map_err(|e| Error::MalformedSrdf(e.to_string()))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(Error::MalformedSrdf(format!(
            "the root element is <{}>, not <robot>",
            root.tag_name().name()
        )));
    }
    disable_collisions(&doc)
        .map(|n| {
            let attr = |name: &str| {
                n.attribute(name).map(str::to_string).ok_or_else(|| {
                    Error::MalformedSrdf(format!(
                        "<disable_collisions> at {} has no `{name}` attribute",
                        doc.text_pos_at(n.range().start)
                    ))
                })
            };
            Ok(DisabledCollision {
                link1: attr("link1")?,
                link2: attr("link2")?,
                reason: n.attribute("reason").map(str::to_string),
            })
        })
        .collect()
}

/// The `(link1, link2)` pairs of an SRDF's `disable_collisions` entries, leniently:
/// entries without both links are skipped and text that is not XML gives no
/// pairs. [`parse_disabled_collisions`] says what is wrong instead (and is what
/// [`crate::CollisionWorld::new`] uses).
pub fn srdf_disabled_pairs(srdf: &str) -> Vec<(String, String)> {
    let Ok(doc) = parse_document(srdf) else {
        return Vec::new();
    };
    disable_collisions(&doc)
        .filter_map(|n| Some((n.attribute("link1")?.into(), n.attribute("link2")?.into())))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(a: &str, b: &str, reason: Option<&str>) -> DisabledCollision {
        DisabledCollision {
            link1: a.into(),
            link2: b.into(),
            reason: reason.map(str::to_string),
        }
    }

    #[test]
    fn xml_syntax_variants_mean_the_same() {
        let text = r#"<?xml version="1.0"?>
<!DOCTYPE robot>
<!-- a comment that names <disable_collisions link1="c1" link2="c2"/> -->
<robot name='r'>
  <disable_collisions reason="Never" link2="b" link1="a"/>
  <disable_collisions link1 = 'c' link2='d'></disable_collisions>
  <group name="g"><disable_collisions link1="e" link2="f"/></group>
  <![CDATA[ <disable_collisions link1="x" link2="y"/> ]]>
</robot>"#;
        assert_eq!(
            parse_disabled_collisions(text).unwrap(),
            [
                pair("a", "b", Some("Never")),
                pair("c", "d", None),
                pair("e", "f", None)
            ]
        );
        assert_eq!(
            srdf_disabled_pairs(text),
            [("a", "b"), ("c", "d"), ("e", "f")].map(|(a, b)| (a.to_string(), b.to_string()))
        );
    }

    #[test]
    fn entities_are_decoded() {
        let text = r#"<robot><disable_collisions link1="a&amp;b" link2="c&#x41;"/></robot>"#;
        assert_eq!(
            parse_disabled_collisions(text).unwrap(),
            [pair("a&b", "cA", None)]
        );
    }

    #[test]
    fn malformed_xml_is_an_error_saying_what_and_where() {
        for (text, expect) in [
            (
                "<robot><disable_collisions link1=\"a\" link2=\"b\">",
                "opened but never closed",
            ),
            (
                "<robot>\n  <disable_collisions link1=\"a link2=\"b\"/>\n</robot>",
                " at 2:",
            ),
            ("<robot></robt>", " at 1:8"),
            ("not xml at all", " at 1:1"),
            ("", "does not have a root node"),
        ] {
            let e = parse_disabled_collisions(text).unwrap_err();
            assert!(matches!(e, Error::MalformedSrdf(_)), "{text:?}: {e}");
            let msg = e.to_string();
            assert!(
                msg.starts_with("malformed SRDF: ") && msg.contains(expect),
                "{text:?}: {msg}"
            );
            assert!(srdf_disabled_pairs(text).is_empty(), "{text:?}");
        }
    }

    #[test]
    fn a_root_other_than_robot_is_an_error() {
        let e = parse_disabled_collisions("<launch/>").unwrap_err();
        assert!(e.to_string().contains("<launch>, not <robot>"), "{e}");
    }

    #[test]
    fn an_entry_without_both_links_is_an_error_naming_the_attribute() {
        let text = "<robot>\n  <disable_collisions link1=\"a\" link2=\"b\"/>\n  <disable_collisions link1=\"a\"/>\n</robot>";
        let e = parse_disabled_collisions(text).unwrap_err();
        assert!(e.to_string().contains("at 3:3 has no `link2`"), "{e}");
        // The lenient form keeps the good entry, as the string scanner did.
        assert_eq!(srdf_disabled_pairs(text), [("a".into(), "b".into())]);
    }

    #[test]
    fn no_entries_is_not_an_error() {
        assert!(parse_disabled_collisions("<robot name=\"r\"/>")
            .unwrap()
            .is_empty());
    }
}

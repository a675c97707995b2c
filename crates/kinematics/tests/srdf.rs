//! The SRDF parser on the real SRDFs (the embedded ones and example-robot-data's),
//! and what `CollisionWorld::new` does with a malformed one.
mod common;
use common::*;
use kinematics::{
    collision, parse_disabled_collisions, srdf_disabled_pairs, CollisionOptions, CollisionWorld,
    Error, Model,
};
use std::sync::Arc;

const REAL: [(&str, usize); 4] = [
    ("assets/robots/panda_arm.srdf", 34),
    ("assets/robots/bimanual.srdf", 101),
    (
        "robots/example-robot-data/robots/panda_description/srdf/panda.srdf",
        35,
    ),
    (
        "robots/example-robot-data/robots/ur_description/srdf/ur5.srdf",
        10,
    ),
];

fn read(rel: &str) -> String {
    let path = if rel.starts_with("assets/") {
        repo(rel)
    } else {
        shared(rel)
    };
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The string scanner the XML parser replaced, as the oracle of "same pairs as
/// before": it agrees with XML on files without commented-out entries, which
/// all the real ones are.
fn scanner(srdf: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = srdf;
    while let Some(i) = rest.find("<disable_collisions") {
        rest = &rest[i + 1..];
        let end = rest.find('>').unwrap_or(rest.len());
        let tag = &rest[..end];
        let attr = |name: &str| -> Option<String> {
            let key = format!("{name}=");
            let k = tag.find(&key)? + key.len();
            let q = tag[k..].chars().next()?;
            let v = &tag[k + 1..];
            let e = v.find(q)?;
            Some(v[..e].to_string())
        };
        if let (Some(a), Some(b)) = (attr("link1"), attr("link2")) {
            out.push((a, b));
        }
    }
    out
}

#[test]
fn real_srdfs_give_the_scanners_pairs_in_order() {
    for (rel, count) in REAL {
        let text = read(rel);
        let parsed = parse_disabled_collisions(&text).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert_eq!(parsed.len(), count, "{rel}");
        let pairs: Vec<_> = parsed
            .iter()
            .map(|d| (d.link1.clone(), d.link2.clone()))
            .collect();
        assert_eq!(pairs, scanner(&text), "{rel}");
        assert_eq!(srdf_disabled_pairs(&text), pairs, "{rel}");
        assert_eq!(collision::srdf_disabled_pairs(&text), pairs, "{rel}");
    }
}

#[test]
fn reasons_are_read_where_given() {
    let panda = parse_disabled_collisions(&read(REAL[2].0)).unwrap();
    let hand = panda
        .iter()
        .find(|d| d.link1 == "panda_hand" && d.link2 == "panda_leftfinger")
        .unwrap();
    assert_eq!(hand.reason.as_deref(), Some("Adjacent"));
    assert!(panda.iter().all(|d| d.reason.is_some()));
    let ur5 = parse_disabled_collisions(&read(REAL[3].0)).unwrap();
    assert!(ur5.iter().all(|d| d.reason.is_none()));
}

fn panda_arm() -> Arc<Model> {
    let urdf = std::fs::read_to_string(repo("assets/robots/panda_arm.urdf")).unwrap();
    Arc::new(Model::from_urdf_str(&urdf, "panda_link0", "panda_hand_tcp").unwrap())
}

#[test]
fn collision_world_rejects_a_malformed_srdf_naming_the_problem() {
    let truncated = read(REAL[0].0).replace("</robot>", "");
    let missing_link = read(REAL[0].0).replacen(" link2=", " lnk2=", 1);
    for (srdf, expect) in [
        (truncated, "malformed SRDF: "),
        (missing_link, "has no `link2` attribute"),
        ("<launch/>".to_string(), "not <robot>"),
    ] {
        let opts = CollisionOptions {
            srdf: Some(srdf),
            ..CollisionOptions::default()
        };
        let e = CollisionWorld::new(panda_arm(), &opts).unwrap_err();
        assert!(matches!(e, Error::MalformedSrdf(_)), "{e}");
        assert!(e.to_string().contains(expect), "{e}");
    }
}

#[test]
fn collision_world_skips_the_srdfs_pairs() {
    // An SRDF without entries skips only adjacent links: fewer pairs with the real one.
    let with = CollisionWorld::new(
        panda_arm(),
        &CollisionOptions {
            srdf: Some(read(REAL[0].0)),
            ..CollisionOptions::default()
        },
    )
    .unwrap();
    let empty = CollisionWorld::new(
        panda_arm(),
        &CollisionOptions {
            srdf: Some("<robot name=\"panda_arm\"/>".into()),
            ..CollisionOptions::default()
        },
    )
    .unwrap();
    assert!(with.self_pair_count() < empty.self_pair_count());
}

//! `builtin_variants`: every built-in belongs to exactly one family, listed in gallery order.

use softgpu_scene::builtin::{builtin_variants, builtins};

#[test]
fn every_builtin_lists_its_family_in_gallery_order() {
    let all: Vec<&str> = builtins().iter().map(|b| b.name).collect();
    for name in &all {
        let family = builtin_variants(name).unwrap_or_else(|| panic!("{name} has no family"));
        assert!(family.contains(name), "{name} is not among its own variants {family:?}");
        // A family is a contiguous run of the gallery order.
        let start = all.iter().position(|n| *n == family[0]).expect("family member is a built-in");
        assert_eq!(&all[start..start + family.len()], &family[..], "{name}'s family is not a gallery run");
        for other in &family {
            assert_eq!(builtin_variants(other).as_ref(), Some(&family), "{other} and {name} disagree on their family");
        }
    }
}

#[test]
fn siblings_are_the_technique_variants() {
    let sv = builtin_variants("sv-zfail").expect("sv-zfail is a built-in");
    assert!(sv.iter().all(|n| n.starts_with("sv-")), "{sv:?}");
    assert!(sv.contains(&"sv-zpass") && sv.contains(&"sv-parity"), "{sv:?}");
    let sm = builtin_variants("sm-pcf-2x2").expect("sm-pcf-2x2 is a built-in");
    assert!(sm.contains(&"sm-pcf-4x4") && sm.contains(&"sm-bias-acne"), "{sm:?}");
    assert!(!sm.iter().any(|n| n.starts_with("sv-")), "{sm:?}");
    assert_eq!(builtin_variants("no-such-scene"), None);
}

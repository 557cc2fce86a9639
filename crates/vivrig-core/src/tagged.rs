//! Configuration enums tagged by a `kind` field (`{"kind": "twin", ...}`), deserialized so that
//! an error inside a variant still names its field by its whole path (`backend.fluid.rho`).
//! serde's derived internally tagged enums buffer the variant's content and so lose the path
//! below the enum; these take the content as a JSON value, pick the variant by its tag and
//! deserialize the rest with the path tracked, joining the paths on the way out.

/// Marks a path carried inside an error's message, between two of these.
const MARK: char = '\u{1F}';

/// An error message that carries `path` below the field it is reported at.
pub(crate) fn with_path(path: &str, message: &str) -> String {
    match split(message) {
        Some((inner, msg)) => format!("{MARK}{}{MARK}{msg}", join(path, inner)),
        None => format!("{MARK}{path}{MARK}{message}"),
    }
}

/// (the path carried in `message`, the rest of it), if it carries one.
pub(crate) fn split(message: &str) -> Option<(&str, &str)> {
    let rest = message.strip_prefix(MARK)?;
    let end = rest.find(MARK)?;
    Some((&rest[..end], &rest[end + MARK.len_utf8()..]))
}

/// `outer.inner`, where either may be empty or ".".
pub(crate) fn join(outer: &str, inner: &str) -> String {
    match (outer, inner) {
        ("" | ".", i) => i.to_string(),
        (o, "" | ".") => o.to_string(),
        (o, i) if i.starts_with('[') => format!("{o}{i}"),
        (o, i) => format!("{o}.{i}"),
    }
}

/// The variant named `kind` of `value` deserialized as `T`, the tag removed.
pub(crate) fn variant<T: serde::de::DeserializeOwned, E: serde::de::Error>(
    mut value: serde_json::Value,
) -> Result<T, E> {
    if let Some(map) = value.as_object_mut() {
        map.remove("kind");
    }
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        E::custom(with_path(&path, &e.into_inner().to_string()))
    })
}

/// `impl Deserialize` for an enum whose variants are named by `kind`: each a newtype over its
/// configuration, or a unit.
macro_rules! tagged_enum {
    ($enum:ident { $($tag:literal => $variant:ident $( ( $ty:ty ) )?),+ $(,)? }) => {
        impl<'de> serde::Deserialize<'de> for $enum {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                use serde::de::Error as _;
                let value = serde_json::Value::deserialize(d)?;
                let kind = value
                    .get("kind")
                    .and_then(serde_json::Value::as_str)
                    .ok_or_else(|| D::Error::missing_field("kind"))?
                    .to_string();
                match kind.as_str() {
                    $( $tag => $crate::tagged::tagged_enum!(@arm value, $variant $( ( $ty ) )?), )+
                    other => Err(D::Error::unknown_variant(other, &[$($tag),+])),
                }
            }
        }
    };
    (@arm $value:ident, $variant:ident ( $ty:ty )) => {
        Ok(Self::$variant($crate::tagged::variant::<$ty, D::Error>($value)?))
    };
    (@arm $value:ident, $variant:ident) => {{
        let extra: Vec<String> = $value
            .as_object()
            .map(|m| m.keys().filter(|k| *k != "kind").cloned().collect())
            .unwrap_or_default();
        match extra.first() {
            Some(k) => Err(D::Error::unknown_field(k, &["kind"])),
            None => Ok(Self::$variant),
        }
    }};
}
pub(crate) use tagged_enum;

//! The text forms of wires and signal names: `"a.out[2] -> b.in1"`, `"susp_rr.damper.f"`.

/// One end of a wire or a signal name: a block (path), a port and maybe an element index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// Block name (in a connection) or flattened block path (in a signal name).
    pub block: String,
    /// Port name.
    pub port: String,
    /// Element picked with `[i]` (0-based).
    pub index: Option<usize>,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.block, self.port)?;
        if let Some(i) = self.index {
            write!(f, "[{i}]")?;
        }
        Ok(())
    }
}

/// Whether `name` is a valid block, port or parameter name: a letter or `_`, then letters,
/// digits or `_`.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Splits a trailing `[i]` off `text`.
fn split_index(text: &str) -> Result<(&str, Option<usize>), String> {
    let Some(open) = text.find('[') else {
        return Ok((text, None));
    };
    let inner = text[open + 1..]
        .strip_suffix(']')
        .ok_or_else(|| format!("`{text}`: an element index is written `[i]` at the end"))?;
    let index = inner
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("`{text}`: the element index `{inner}` is not a whole number ≥ 0"))?;
    Ok((&text[..open], Some(index)))
}

/// Parses `block.port` or `block.port[i]` as written in a connection (the block is a local
/// name, without dots).
pub fn parse_local(text: &str) -> Result<Endpoint, String> {
    let text = text.trim();
    let (body, index) = split_index(text)?;
    let (block, port) = body
        .split_once('.')
        .ok_or_else(|| format!("`{text}` is not `block.port`"))?;
    for (what, name) in [("block", block), ("port", port)] {
        if !is_identifier(name) {
            return Err(format!(
                "`{text}`: `{name}` is not a valid {what} name (letters, digits and `_`, not starting with a digit)"
            ));
        }
    }
    Ok(Endpoint {
        block: block.to_string(),
        port: port.to_string(),
        index,
    })
}

/// Parses a signal name `path.port` or `path.port[i]`, the path being a flattened block path
/// that may hold dots (`corner_rr.tire.fz`).
pub fn parse_signal(text: &str) -> Result<Endpoint, String> {
    let text = text.trim();
    let (body, index) = split_index(text)?;
    let (block, port) = body
        .rsplit_once('.')
        .ok_or_else(|| format!("`{text}` is not a signal name `block.port`"))?;
    if !block.split('.').all(is_identifier) || !is_identifier(port) {
        return Err(format!("`{text}` is not a valid signal name `block.port`"));
    }
    Ok(Endpoint {
        block: block.to_string(),
        port: port.to_string(),
        index,
    })
}

/// Parses a connection `"source -> destination"`; the destination takes no element index.
pub fn parse_connection(text: &str) -> Result<(Endpoint, Endpoint), String> {
    let (from, to) = text
        .split_once("->")
        .ok_or_else(|| format!("`{text}` is not a connection `a.out -> b.in`"))?;
    if to.contains("->") {
        return Err(format!(
            "`{text}` has more than one `->`; write one connection per line"
        ));
    }
    let from = parse_local(from)?;
    let to = parse_local(to)?;
    if to.index.is_some() {
        return Err(format!(
            "`{text}`: a destination takes the whole port; to build a vector use a `mux` block"
        ));
    }
    Ok((from, to))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connections_parse() {
        let (a, b) = parse_connection(" a.out[2] ->  b.in1 ").unwrap();
        assert_eq!(a.to_string(), "a.out[2]");
        assert_eq!(b.to_string(), "b.in1");
        assert!(parse_connection("a.out b.in").is_err());
        assert!(parse_connection("a.out -> b.in[0]").is_err());
        assert!(
            parse_connection("a.out[x] -> b.in")
                .unwrap_err()
                .contains("`x`")
        );
        assert!(parse_connection("a -> b.in").is_err());
        assert!(parse_connection("1a.out -> b.in").is_err());
    }

    #[test]
    fn signal_names_split_at_the_last_dot() {
        let s = parse_signal("corner_rr.tire.fz").unwrap();
        assert_eq!(
            (s.block.as_str(), s.port.as_str()),
            ("corner_rr.tire", "fz")
        );
        let s = parse_signal("chassis.euler[0]").unwrap();
        assert_eq!(s.index, Some(0));
        assert!(parse_signal("x").is_err());
    }
}

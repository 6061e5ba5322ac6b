//! docs/json.md as a schema: the objects' key tables and examples, read
//! from the page, and a check of printed JSON against them (keys in the
//! page's order, none unknown, every `always` key present, every value of
//! its type).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};

/// A JSON value that keeps its keys in the order they were printed and
/// tells whole numbers from others.
#[derive(Clone, Debug, PartialEq)]
pub enum J {
    Null,
    Bool(bool),
    Int(u64),
    Num(f64),
    Str(String),
    Arr(Vec<J>),
    Obj(Vec<(String, J)>),
}

impl J {
    /// Parses one line of JSON.
    pub fn parse(line: &str) -> J {
        serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
    }

    fn get(&self, key: &str) -> Option<&J> {
        match self {
            J::Obj(entries) => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
}

impl<'de> Deserialize<'de> for J {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(JVisitor)
    }
}

struct JVisitor;

impl<'de> Visitor<'de> for JVisitor {
    type Value = J;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("JSON")
    }
    fn visit_unit<E>(self) -> Result<J, E> {
        Ok(J::Null)
    }
    fn visit_none<E>(self) -> Result<J, E> {
        Ok(J::Null)
    }
    fn visit_bool<E>(self, v: bool) -> Result<J, E> {
        Ok(J::Bool(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<J, E> {
        Ok(J::Int(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<J, E> {
        Ok(if v >= 0 {
            J::Int(v as u64)
        } else {
            J::Num(v as f64)
        })
    }
    fn visit_f64<E>(self, v: f64) -> Result<J, E> {
        Ok(J::Num(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<J, E> {
        Ok(J::Str(v.to_string()))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<J, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element()? {
            items.push(item);
        }
        Ok(J::Arr(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<J, A::Error> {
        let mut entries = Vec::new();
        while let Some((k, v)) = map.next_entry::<String, J>()? {
            entries.push((k, v));
        }
        Ok(J::Obj(entries))
    }
}

/// One row of an object's table.
#[derive(Clone, Debug)]
struct Field {
    key: String,
    ty: String,
    present: String,
}

/// The objects of docs/json.md and their examples.
pub struct Schema {
    objects: BTreeMap<String, Vec<Field>>,
    examples: BTreeMap<String, Vec<String>>,
}

impl Schema {
    /// Reads docs/json.md.
    pub fn from_doc() -> Schema {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/json.md");
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        Self::parse(&text)
    }

    fn parse(text: &str) -> Schema {
        let mut objects = BTreeMap::new();
        let mut examples: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut section: Option<String> = None;
        let mut in_keys = false;
        let mut in_example = false;
        for line in text.lines() {
            if let Some(name) = line
                .strip_prefix("## `")
                .and_then(|rest| rest.strip_suffix('`'))
            {
                section = Some(name.to_string());
                in_keys = false;
                continue;
            }
            let Some(name) = &section else { continue };
            if line.starts_with("| key | type | present |") {
                in_keys = true;
                objects.insert(name.clone(), Vec::new());
                continue;
            }
            if line == "```json" {
                in_example = true;
                continue;
            }
            if line == "```" {
                in_example = false;
                continue;
            }
            if in_example {
                examples
                    .entry(name.clone())
                    .or_default()
                    .push(line.to_string());
            } else if in_keys && line.starts_with("| `") {
                let cells: Vec<&str> = line.split('|').map(str::trim).collect();
                objects.get_mut(name).unwrap().push(Field {
                    key: cells[1].trim_matches('`').to_string(),
                    ty: cells[2].to_string(),
                    present: cells[3].to_string(),
                });
            } else if !line.starts_with('|') {
                in_keys = false;
            }
        }
        Schema { objects, examples }
    }

    /// The names of the objects the page defines (`source` apart).
    pub fn names(&self) -> BTreeSet<String> {
        self.objects.keys().cloned().collect()
    }

    /// The page's example lines of `name`.
    pub fn examples(&self, name: &str) -> &[String] {
        self.examples.get(name).map_or(&[], |v| v.as_slice())
    }

    /// Checks one printed line against object `name`; returns the objects
    /// checked (`name` and those nested in it).
    pub fn check_line(&self, name: &str, line: &str) -> BTreeSet<String> {
        let mut seen = BTreeSet::new();
        if let Err(e) = self.check(name, &J::parse(line), &mut seen) {
            panic!("{line}\nis not a `{name}` of docs/json.md: {e}");
        }
        seen
    }

    /// The fields of `name` with `...x` rows replaced by the fields of `x`,
    /// each with the condition it is printed under.
    fn expanded(&self, name: &str) -> Result<Vec<Field>, String> {
        let fields = self
            .objects
            .get(name)
            .ok_or_else(|| format!("docs/json.md has no object `{name}`"))?;
        let mut out = Vec::new();
        for f in fields {
            match f.key.strip_prefix("...") {
                Some(inner) => {
                    for g in self.expanded(inner)? {
                        let present = if f.present == "always" {
                            g.present
                        } else if g.present == "always" {
                            f.present.clone()
                        } else {
                            format!("{} and {}", f.present, g.present)
                        };
                        out.push(Field { present, ..g });
                    }
                }
                None => out.push(f.clone()),
            }
        }
        Ok(out)
    }

    fn check(&self, name: &str, value: &J, seen: &mut BTreeSet<String>) -> Result<(), String> {
        seen.insert(name.to_string());
        let J::Obj(entries) = value else {
            return Err(format!("not an object: {value:?}"));
        };
        let fields = self.expanded(name)?;
        let mut next = 0;
        for (key, v) in entries {
            let at = fields[next..]
                .iter()
                .position(|f| &f.key == key)
                .map(|i| i + next)
                .ok_or_else(|| {
                    if fields.iter().any(|f| &f.key == key) {
                        format!("key `{key}` out of the page's order")
                    } else {
                        format!("key `{key}` is not in the page's table")
                    }
                })?;
            self.check_type(&fields[at].ty, v, seen)
                .map_err(|e| format!("`{key}`: {e}"))?;
            next = at + 1;
        }
        for f in &fields {
            let printed = entries.iter().any(|(k, _)| k == &f.key);
            // "when `x` is true": printed exactly when the object's x is true.
            let condition = f
                .present
                .strip_prefix("when `")
                .and_then(|rest| rest.strip_suffix("` is true"))
                .map(|flag| value.get(flag) == Some(&J::Bool(true)));
            let required = f.present == "always" || condition == Some(true);
            if required && !printed {
                return Err(format!("`{}` ({}) is missing", f.key, f.present));
            }
            if condition == Some(false) && printed {
                return Err(format!(
                    "`{}` is printed but should not be ({})",
                    f.key, f.present
                ));
            }
        }
        Ok(())
    }

    fn check_type(&self, ty: &str, v: &J, seen: &mut BTreeSet<String>) -> Result<(), String> {
        if let Some(inner) = ty.strip_suffix(" or null") {
            return if *v == J::Null {
                Ok(())
            } else {
                self.check_type(inner, v, seen)
            };
        }
        if let Some((inner, len)) = ty.strip_suffix(']').and_then(|t| t.rsplit_once('[')) {
            let J::Arr(items) = v else {
                return Err(format!("expected {ty}, got {v:?}"));
            };
            if !len.is_empty() && items.len() != len.parse::<usize>().unwrap() {
                return Err(format!("expected {ty}, got {} items", items.len()));
            }
            return items
                .iter()
                .try_for_each(|item| self.check_type(inner, item, seen));
        }
        let ok = match (ty, v) {
            ("integer", J::Int(_)) => true,
            ("number", J::Int(_) | J::Num(_)) => true,
            ("boolean", J::Bool(_)) => true,
            ("string", J::Str(_)) => true,
            ("source", J::Null) => true,
            ("source", J::Obj(entries)) => {
                let keys: Vec<&str> = entries.iter().map(|(k, _)| k.as_str()).collect();
                (keys == ["model"] || keys == ["node", "primitive"])
                    && entries.iter().all(|(_, v)| matches!(v, J::Int(_)))
            }
            (object, J::Obj(_)) if self.objects.contains_key(object) => {
                return self.check(object, v, seen);
            }
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(format!("expected {ty}, got {v:?}"))
        }
    }
}

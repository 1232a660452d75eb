//! A bounded cache of identical requests.
//!
//! The key is the method, the URL and the request body as canonical JSON (object keys
//! sorted, no whitespace), so two requests that differ only in key order hit the same
//! entry. When full, the least recently used entry is dropped (a linear scan: the cache
//! is meant for tens to thousands of entries). Only successful responses are stored.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use serde_json::Value;

/// Writes `value` as canonical JSON: object keys sorted, no whitespace.
pub fn canonical_json(value: &Value) -> String {
    let mut out = String::new();
    write_canonical(value, &mut out);
    out
}

fn write_canonical(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            let mut entries: Vec<(&String, &Value)> = map.iter().collect();
            entries.sort_by(|a, b| a.0.cmp(b.0));
            out.push('{');
            for (i, (key, item)) in entries.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(key.clone()).to_string());
                out.push(':');
                write_canonical(item, out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(item, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

/// The cache key of one request.
pub fn request_key(method: &str, url: &str, body: &Value) -> String {
    format!("{method} {url}\n{}", canonical_json(body))
}

#[derive(Debug, Default)]
struct Entries {
    map: HashMap<String, (Value, u64)>,
    tick: u64,
    hits: u64,
}

/// A bounded least-recently-used cache of JSON responses, shared by clones.
#[derive(Debug, Clone)]
pub struct ResponseCache {
    capacity: usize,
    entries: Arc<Mutex<Entries>>,
}

impl ResponseCache {
    /// A cache holding at most `capacity` responses (0 stores nothing).
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity,
            entries: Arc::new(Mutex::new(Entries::default())),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Entries> {
        self.entries
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The stored response for `key`, marking it as recently used.
    pub fn get(&self, key: &str) -> Option<Value> {
        let mut entries = self.lock();
        entries.tick += 1;
        let tick = entries.tick;
        let found = entries.map.get_mut(key).map(|(value, used)| {
            *used = tick;
            value.clone()
        });
        if found.is_some() {
            entries.hits += 1;
        }
        found
    }

    /// Stores `value` under `key`, dropping the least recently used entry when full.
    pub fn insert(&self, key: String, value: Value) {
        if self.capacity == 0 {
            return;
        }
        let mut entries = self.lock();
        entries.tick += 1;
        let tick = entries.tick;
        if !entries.map.contains_key(&key) && entries.map.len() >= self.capacity {
            let oldest = entries
                .map
                .iter()
                .min_by_key(|(_, (_, used))| *used)
                .map(|(k, _)| k.clone());
            if let Some(oldest) = oldest {
                entries.map.remove(&oldest);
            }
        }
        entries.map.insert(key, (value, tick));
    }

    /// Entries stored now.
    pub fn len(&self) -> usize {
        self.lock().map.len()
    }

    /// True when nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Lookups answered from the cache so far.
    pub fn hits(&self) -> u64 {
        self.lock().hits
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn canonical_json_ignores_key_order_and_keeps_array_order() {
        let a: Value = serde_json::from_str(r#"{"b":1,"a":{"y":[1,2],"x":"s"}}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{"a":{"x":"s","y":[1,2]},"b":1}"#).unwrap();
        let c: Value = serde_json::from_str(r#"{"a":{"x":"s","y":[2,1]},"b":1}"#).unwrap();
        assert_eq!(canonical_json(&a), canonical_json(&b));
        assert_ne!(canonical_json(&a), canonical_json(&c));
        assert_eq!(canonical_json(&a), r#"{"a":{"x":"s","y":[1,2]},"b":1}"#);
    }

    #[test]
    fn least_recently_used_entry_is_evicted() {
        let cache = ResponseCache::new(2);
        cache.insert("a".into(), json!(1));
        cache.insert("b".into(), json!(2));
        assert_eq!(cache.get("a"), Some(json!(1)));
        cache.insert("c".into(), json!(3));
        assert_eq!(cache.len(), 2);
        assert_eq!(cache.get("b"), None);
        assert_eq!(cache.get("a"), Some(json!(1)));
        assert_eq!(cache.get("c"), Some(json!(3)));
        assert_eq!(cache.hits(), 3);
    }

    #[test]
    fn zero_capacity_stores_nothing() {
        let cache = ResponseCache::new(0);
        cache.insert("a".into(), json!(1));
        assert!(cache.is_empty());
        assert_eq!(cache.get("a"), None);
    }

    #[test]
    fn key_includes_method_and_url() {
        let body = json!({"x": 1});
        assert_ne!(
            request_key("POST", "http://a/x", &body),
            request_key("POST", "http://a/y", &body)
        );
        assert_ne!(
            request_key("GET", "http://a/x", &body),
            request_key("POST", "http://a/x", &body)
        );
    }
}

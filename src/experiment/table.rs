//! A small table type that prints as markdown (to paste into a paper) and as JSON.

use serde_json::{json, Value};

/// One cell of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Free text.
    Text(String),
    /// A number printed with this many decimals (NaN prints as `–`, JSON `null`).
    Num(f64, usize),
    /// An integer.
    Int(i64),
    /// No value (`–`, JSON `null`).
    Missing,
}

impl Cell {
    /// A text cell.
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    /// The cell as markdown text.
    pub fn to_markdown(&self) -> String {
        match self {
            Cell::Text(s) => s.replace('|', "\\|").replace('\n', " "),
            Cell::Num(x, d) if x.is_finite() => format!("{x:.d$}"),
            Cell::Num(..) | Cell::Missing => "–".into(),
            Cell::Int(i) => i.to_string(),
        }
    }

    /// The cell as JSON (numbers stay numbers).
    pub fn to_json(&self) -> Value {
        match self {
            Cell::Text(s) => json!(s),
            Cell::Num(x, _) if x.is_finite() => json!(x),
            Cell::Num(..) | Cell::Missing => Value::Null,
            Cell::Int(i) => json!(i),
        }
    }

    /// The numeric value, if any.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Cell::Num(x, _) if x.is_finite() => Some(*x),
            Cell::Int(i) => Some(*i as f64),
            _ => None,
        }
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Cell {
        Cell::Text(s.to_string())
    }
}

impl From<String> for Cell {
    fn from(s: String) -> Cell {
        Cell::Text(s)
    }
}

impl From<usize> for Cell {
    fn from(i: usize) -> Cell {
        Cell::Int(i as i64)
    }
}

/// A titled table with named columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// A short identifier (stable, for JSON consumers and tests).
    pub id: String,
    /// The caption.
    pub title: String,
    /// Column headers.
    pub columns: Vec<String>,
    /// Rows, each with one cell per column.
    pub rows: Vec<Vec<Cell>>,
    /// Notes printed under the table.
    pub notes: Vec<String>,
}

impl Table {
    /// An empty table.
    pub fn new(id: &str, title: impl Into<String>, columns: &[&str]) -> Table {
        Table {
            id: id.to_string(),
            title: title.into(),
            columns: columns.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// An empty table with owned column names.
    pub fn with_columns(id: &str, title: impl Into<String>, columns: Vec<String>) -> Table {
        Table {
            id: id.to_string(),
            title: title.into(),
            columns,
            rows: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Appends a row, padded with [`Cell::Missing`] (or cut) to the column count.
    pub fn push(&mut self, mut row: Vec<Cell>) {
        row.resize(self.columns.len(), Cell::Missing);
        self.rows.push(row);
    }

    /// Adds a note.
    pub fn note(&mut self, s: impl Into<String>) {
        self.notes.push(s.into());
    }

    /// The index of a column by header.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The table as markdown: a bold caption, the pipe table, the notes.
    pub fn to_markdown(&self) -> String {
        let mut s = format!("**{}**\n\n", self.title);
        let cells: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| r.iter().map(Cell::to_markdown).collect())
            .collect();
        let head: Vec<String> = self.columns.iter().map(|c| c.replace('|', "\\|")).collect();
        let mut w: Vec<usize> = head.iter().map(|h| h.chars().count().max(3)).collect();
        for r in &cells {
            for (k, c) in r.iter().enumerate() {
                w[k] = w[k].max(c.chars().count());
            }
        }
        let line = |r: &[String]| -> String {
            let parts: Vec<String> = r
                .iter()
                .enumerate()
                .map(|(k, c)| format!("{c}{}", " ".repeat(w[k] - c.chars().count())))
                .collect();
            format!("| {} |\n", parts.join(" | "))
        };
        s.push_str(&line(&head));
        let dashes: Vec<String> = w.iter().map(|&k| "-".repeat(k)).collect();
        s.push_str(&line(&dashes));
        for r in &cells {
            s.push_str(&line(r));
        }
        for n in &self.notes {
            s.push_str(&format!("\n{n}\n"));
        }
        s
    }

    /// The table as JSON: `{"id", "title", "columns", "rows": [[..]], "notes"}`.
    pub fn to_json(&self) -> Value {
        let rows: Vec<Value> = self
            .rows
            .iter()
            .map(|r| Value::Array(r.iter().map(Cell::to_json).collect()))
            .collect();
        json!({
            "id": self.id,
            "title": self.title,
            "columns": self.columns,
            "rows": rows,
            "notes": self.notes,
        })
    }
}

/// `100 k / n` (NaN when `n` is 0).
pub fn percent(k: usize, n: usize) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        100.0 * k as f64 / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_and_json() {
        let mut t = Table::new("t", "A table", &["name", "x"]);
        t.push(vec!["a|b".into(), Cell::Num(1.234, 1)]);
        t.push(vec![Cell::Int(7)]);
        t.note("note");
        let md = t.to_markdown();
        assert_eq!(
            md,
            "**A table**\n\n| name | x   |\n| ---- | --- |\n| a\\|b | 1.2 |\n| 7    | –   |\n\nnote\n"
        );
        let j = t.to_json();
        assert_eq!(j["rows"][0][1], json!(1.234));
        assert_eq!(j["rows"][1][1], Value::Null);
        assert!(percent(1, 0).is_nan());
        assert_eq!(percent(1, 4), 25.0);
    }
}

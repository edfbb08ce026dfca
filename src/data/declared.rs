//! What a discrete reader needs from a network that declares the states: the states of a
//! column by its name. `network::BayesNet` implements it; the data module knows no network.

/// A source of declared states (a network): reading data against it maps each column's
/// labels to the states it declares, in its order.
pub trait DeclaredStates {
    /// The source's name, for errors (`column 'X' is not a variable of network 'NAME'`).
    fn source_name(&self) -> &str;
    /// The declared states of the variable `name`, or `None` when it has no such variable.
    fn declared_states(&self, name: &str) -> Option<&[String]>;
}

#[cfg(test)]
pub(crate) mod tests {
    use super::DeclaredStates;

    /// Declared states without a network, for the readers' tests.
    pub(crate) struct Declared {
        name: String,
        vars: Vec<(String, Vec<String>)>,
    }

    impl Declared {
        pub(crate) fn new(name: &str, vars: &[(&str, &[&str])]) -> Declared {
            Declared {
                name: name.to_string(),
                vars: vars
                    .iter()
                    .map(|(v, s)| (v.to_string(), s.iter().map(|x| x.to_string()).collect()))
                    .collect(),
            }
        }
    }

    impl DeclaredStates for Declared {
        fn source_name(&self) -> &str {
            &self.name
        }
        fn declared_states(&self, name: &str) -> Option<&[String]> {
            self.vars
                .iter()
                .find(|(v, _)| v == name)
                .map(|(_, s)| s.as_slice())
        }
    }
}

//! Weights from a safetensors file into a network's variables, checked tensor by tensor.

use std::collections::HashMap;
use std::path::Path;

use safetensors::SafeTensors;

use tch::{Kind, Tensor, nn, nn::VarStore};

use crate::error::PolicyError;

/// Copies every variable of `store` from the safetensors file at `path`. The file must hold
/// exactly the store's variables, each float32, finite and of the variable's shape: libtorch's
/// own copy would broadcast a wrong shape or change a variable's dtype without a word.
pub(crate) fn load_checked(
    store: &VarStore,
    path: &Path,
    architecture: &'static str,
) -> Result<(), PolicyError> {
    let mut file: HashMap<String, tch::Tensor> = tch::Tensor::read_safetensors(path)
        .map_err(|e| PolicyError::Weights {
            path: path.to_owned(),
            message: e.to_string(),
        })?
        .into_iter()
        .collect();
    let mut variables: Vec<_> = store.variables().into_iter().collect();
    variables.sort_by(|a, b| a.0.cmp(&b.0));
    let _no_grad = tch::no_grad_guard();
    for (name, mut variable) in variables {
        let source = file
            .remove(&name)
            .ok_or_else(|| PolicyError::MissingTensor {
                architecture,
                name: name.clone(),
            })?;
        if source.kind() != Kind::Float {
            return Err(PolicyError::Dtype {
                name,
                found: format!("{:?}", source.kind()),
            });
        }
        if source.size() != variable.size() {
            return Err(PolicyError::Shape {
                name,
                found: source.size(),
                expected: variable.size(),
            });
        }
        if !bool::try_from(source.isfinite().all()).unwrap_or(false) {
            return Err(PolicyError::NonFinite { name });
        }
        variable.copy_(&source);
    }
    let mut extra: Vec<String> = file.into_keys().collect();
    extra.sort();
    match extra.into_iter().next() {
        Some(name) => Err(PolicyError::UnexpectedTensor { architecture, name }),
        None => Ok(()),
    }
}

/// The string metadata of the safetensors header at `path` (empty where it has none).
pub(crate) fn read_metadata(path: &Path) -> Result<HashMap<String, String>, PolicyError> {
    let unreadable = |message: String| PolicyError::Weights {
        path: path.to_owned(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| unreadable(e.to_string()))?;
    let (_, header) =
        SafeTensors::read_metadata(&bytes).map_err(|e| unreadable(format!("{e:?}")))?;
    Ok(header.metadata().clone().unwrap_or_default())
}

/// Another handle on `layer`'s weights (no copy): what [`crate::Policy::replica`] is made of.
pub(crate) fn share(layer: &nn::Linear) -> nn::Linear {
    nn::Linear {
        ws: layer.ws.shallow_clone(),
        bs: layer.bs.as_ref().map(Tensor::shallow_clone),
    }
}

//! The RAA3C of §5.1 (Fig. 5.1), defined again with `tch::nn`: the network of
//! `scaffolding.agents.raa3c.RAA3C`, acting on the 84 × 84 agent image (byte / 255).
//!
//! Per environment step it takes S glimpses. A glimpse at the location `(u, v)` ∈ [-1, 1]²
//! reads the k × k patch (k = `glimpse_size`, the thesis' 10) and the `coarse_factor`·k one
//! averaged down to k × k, both around the image point `col = (1 + η·u)/2 · 84`,
//! `row = (1 − η·v)/2 · 84`; a patch covers the pixels `round(col − k/2) + [0, k)` (rounding
//! half to even, as torch rounds) and likewise for rows, and reads 0 outside the image. The
//! glimpse network (patch and location through `glimpse_units[0]` units each, concatenated,
//! two layers of `glimpse_units[1]`) feeds LSTM 1, whose ReLU feeds LSTM 2, whose ReLU feeds
//! LSTM 3 (gates in torch's order i, f, g, o; each started from zero at every step, but for
//! the one the context network starts: `h = c = ReLU(context(avgpool(image)))`). The location
//! network reads LSTM 3 (a hidden layer, μ by tanh, σ by softplus plus `sigma_min`) and places
//! the next glimpse; the policy and the value read LSTM 2 after the last glimpse.
//!
//! Where the locations come from is the caller's choice ([`Glimpses`]): given (the equality
//! test's fixed locations), or drawn from uniforms the caller supplies, so that the draws are
//! a function of the caller's seed and not of libtorch's global generator. A drawn first
//! glimpse (and every glimpse of a `random_locations` policy) is `2u − 1`; a later one is the
//! truncated normal's inverse distribution function at `u`,
//! `μ + σ·Φ⁻¹(Φ(a) + u·(Φ(b) − Φ(a)))` with a, b the standardised ends of [-1, 1] (what
//! `scaffolding.agents.raa3c.sample_location` computes from torch's uniforms), or μ itself.

use std::collections::BTreeMap;
use std::path::Path;

use tch::{Device, Kind, Tensor, nn, nn::Module};
use world2d::AGENT_SIZE;

use crate::card::{Card, Network, Raa3cShape};
use crate::error::PolicyError;
use crate::weights::{load_checked, read_metadata, share};

/// Where the glimpses of a forward pass go.
#[derive(Clone, Copy, Debug)]
pub enum Glimpses<'a> {
    /// At these locations: rows of S × `(u, v)`, one row per image.
    At(&'a [f32]),
    /// Drawn from `uniforms` in [0, 1): rows of 2·S per image, two for each glimpse (see the
    /// module docs); a later glimpse of a learned-location policy is drawn from its
    /// truncated normal (`sample`) or placed at its mean μ.
    Drawn {
        /// Rows of 2·S uniforms.
        uniforms: &'a [f32],
        /// Draw the later glimpses (else at μ).
        sample: bool,
    },
}

/// One forward pass over a batch of images, row-major per image.
#[derive(Clone, Debug, Default)]
pub struct Raa3cOutput {
    /// Action logits `(rows, actions)`, −∞ where not allowed (all allowed in a dead end).
    pub logits: Vec<f32>,
    /// The softmax of the logits `(rows, actions)`: π(a | s).
    pub probabilities: Vec<f32>,
    /// V̂ `(rows,)`.
    pub values: Vec<f32>,
    /// The glimpse locations `(rows, S, 2)`.
    pub locations: Vec<f32>,
    /// The location network's μ `(rows, S − 1, 2)` for glimpses 2 … S (empty for a
    /// `random_locations` policy).
    pub mu: Vec<f32>,
    /// Its σ, likewise.
    pub sigma: Vec<f32>,
}

/// An LSTM cell as `torch.nn.LSTMCell`: `weight_ih (4H, in)`, `weight_hh (4H, H)`, two
/// biases.
#[derive(Debug)]
struct Cell {
    weight_ih: Tensor,
    weight_hh: Tensor,
    bias_ih: Tensor,
    bias_hh: Tensor,
}

impl Cell {
    fn new(path: &nn::Path<'_>, input: i64, hidden: i64) -> Self {
        let zeros = nn::Init::Const(0.0);
        Self {
            weight_ih: path.var("weight_ih", &[4 * hidden, input], zeros),
            weight_hh: path.var("weight_hh", &[4 * hidden, hidden], zeros),
            bias_ih: path.var("bias_ih", &[4 * hidden], zeros),
            bias_hh: path.var("bias_hh", &[4 * hidden], zeros),
        }
    }

    fn replica(&self) -> Self {
        Self {
            weight_ih: self.weight_ih.shallow_clone(),
            weight_hh: self.weight_hh.shallow_clone(),
            bias_ih: self.bias_ih.shallow_clone(),
            bias_hh: self.bias_hh.shallow_clone(),
        }
    }

    /// `(h, c)` after one step from `state` (zero when `None`), with torch's gate order.
    fn step(&self, input: &Tensor, state: Option<&(Tensor, Tensor)>) -> (Tensor, Tensor) {
        let bias = &self.bias_ih + &self.bias_hh;
        let projected = input.linear(&self.weight_ih, Some(&bias));
        let gates = match state {
            None => projected,
            Some((h, _)) => projected + h.linear::<&Tensor>(&self.weight_hh, None),
        };
        let parts = gates.chunk(4, 1);
        let (i, f, g, o) = (&parts[0], &parts[1], &parts[2], &parts[3]);
        let mut c = i.sigmoid() * g.tanh();
        if let Some((_, previous)) = state {
            c += f.sigmoid() * previous;
        }
        (o.sigmoid() * c.tanh(), c)
    }
}

/// The RAA3C with the weights of a policy directory.
#[derive(Debug)]
pub struct Raa3c {
    shape: Raa3cShape,
    n_actions: usize,
    patch: nn::Linear,
    place: nn::Linear,
    merge: [nn::Linear; 2],
    lstm: [Cell; 3],
    context: Option<nn::Linear>,
    location_hidden: nn::Linear,
    mu: nn::Linear,
    sigma: nn::Linear,
    policy: nn::Linear,
    value: nn::Linear,
}

impl Raa3c {
    /// The network the card describes, with the weights of the safetensors file `weights`.
    /// The card's list of tensor shapes must be the one its hyper-parameters make, and the
    /// file must hold exactly those tensors.
    pub fn load(card: &Card, weights: &Path) -> Result<Self, PolicyError> {
        let Network::Raa3c(shape) = &card.network else {
            return Err(PolicyError::Architecture {
                found: card.architecture.name().into(),
            });
        };
        let store = nn::VarStore::new(Device::Cpu);
        let root = store.root();
        let [wide, deep] = shape.glimpse_units.map(|w| w as i64);
        let [l1, l2, l3] = shape.lstm_units.map(|w| w as i64);
        let k = shape.glimpse_size as i64;
        let located = shape.location_units as i64;
        let linear =
            |path: nn::Path<'_>, i: i64, o: i64| nn::linear(path, i, o, Default::default());
        let glimpse = &root / "glimpse";
        let patch = linear(&glimpse / "patch", 2 * k * k, wide);
        let place = linear(&glimpse / "where", 2, wide);
        let merge = [
            linear(&glimpse / "merge" / 0, 2 * wide, deep),
            linear(&glimpse / "merge" / 2, deep, deep),
        ];
        let lstm = [
            Cell::new(&(&root / "lstm1"), deep, l1),
            Cell::new(&(&root / "lstm2"), l1, l2),
            Cell::new(&(&root / "lstm3"), l2, l3),
        ];
        let context = (shape.context_size > 0).then(|| {
            let side = shape.context_size as i64;
            let units = [l1, l2, l3][shape.context_init - 1];
            linear(&root / "context", side * side, units)
        });
        let location = &root / "location";
        let location_hidden = linear(&location / "hidden", l3, located);
        let mu = linear(&location / "mu", located, 2);
        let sigma = linear(&location / "sigma", located, 2);
        let policy = linear(&root / "policy", l2, card.n_actions as i64);
        let value = linear(&root / "value", l2, 1);
        check_card_tensors(&store, &shape.tensors)?;
        check_unshaped(shape, weights)?;
        load_checked(&store, weights, "raa3c")?;
        Ok(Self {
            shape: shape.clone(),
            n_actions: card.n_actions,
            patch,
            place,
            merge,
            lstm,
            context,
            location_hidden,
            mu,
            sigma,
            policy,
            value,
        })
    }

    /// Another handle on the same weights (see [`crate::Policy::replica`]).
    pub(crate) fn replica(&self) -> Self {
        Self {
            shape: self.shape.clone(),
            n_actions: self.n_actions,
            patch: share(&self.patch),
            place: share(&self.place),
            merge: self.merge.each_ref().map(share),
            lstm: self.lstm.each_ref().map(Cell::replica),
            context: self.context.as_ref().map(share),
            location_hidden: share(&self.location_hidden),
            mu: share(&self.mu),
            sigma: share(&self.sigma),
            policy: share(&self.policy),
            value: share(&self.value),
        }
    }

    /// The number of actions (the policy head's width).
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The hyper-parameters.
    #[must_use]
    pub fn shape(&self) -> &Raa3cShape {
        &self.shape
    }

    /// Length of one glimpse vector: the fine and the coarse patch, k² each.
    #[must_use]
    pub fn glimpse_len(&self) -> usize {
        2 * self.shape.glimpse_size * self.shape.glimpse_size
    }

    /// The glimpse vectors `(rows, 2k²)` of `images` (rows of 84 × 84, byte / 255) at
    /// `locations` (rows of `(u, v)`): the fine patch, then the coarse one averaged
    /// `coarse_factor` × `coarse_factor`, each row-major.
    #[must_use]
    pub fn glimpse_vectors(&self, images: &[f32], locations: &[f32]) -> Vec<f32> {
        let k = self.shape.glimpse_size;
        let factor = self.shape.coarse_factor;
        let side = AGENT_SIZE;
        let eta = self.shape.eta as f32;
        let mut out = Vec::with_capacity(locations.len() / 2 * 2 * k * k);
        let mut coarse = vec![0.0f32; k * factor * k * factor];
        for (image, location) in images.chunks(side * side).zip(locations.chunks(2)) {
            // The centre as torch computes it in float32: (1 ± η·x) / 2 · 84.
            let col = (1.0 + eta * location[0]) / 2.0 * side as f32;
            let row = (1.0 - eta * location[1]) / 2.0 * side as f32;
            let pixel = |r: i64, c: i64| {
                if (0..side as i64).contains(&r) && (0..side as i64).contains(&c) {
                    image[r as usize * side + c as usize]
                } else {
                    0.0
                }
            };
            let start =
                |centre: f32, size: usize| (centre - size as f32 / 2.0).round_ties_even() as i64;
            let (r0, c0) = (start(row, k), start(col, k));
            for r in 0..k as i64 {
                for c in 0..k as i64 {
                    out.push(pixel(r0 + r, c0 + c));
                }
            }
            let big = k * factor;
            let (r0, c0) = (start(row, big), start(col, big));
            for r in 0..big {
                for c in 0..big {
                    coarse[r * big + c] = pixel(r0 + r as i64, c0 + c as i64);
                }
            }
            // avg_pool2d's order: the window row by row from 0, then the division.
            let count = (factor * factor) as f32;
            for r in 0..k {
                for c in 0..k {
                    let mut sum = 0.0f32;
                    for dr in 0..factor {
                        for dc in 0..factor {
                            sum += coarse[(r * factor + dr) * big + c * factor + dc];
                        }
                    }
                    out.push(sum / count);
                }
            }
        }
        out
    }

    /// The forward pass over `images` (rows of 84 × 84 float32, byte / 255) with the action
    /// masks `masks` (rows of `n_actions`), its glimpses placed as `glimpses` says.
    ///
    /// # Panics
    /// If the lengths of `images`, `masks` and `glimpses` disagree on the number of rows.
    #[must_use]
    pub fn forward(&self, images: &[f32], masks: &[bool], glimpses: Glimpses<'_>) -> Raa3cOutput {
        let side = AGENT_SIZE;
        assert_eq!(
            images.len() % (side * side),
            0,
            "images come in rows of 84 × 84"
        );
        let rows = images.len() / (side * side);
        let count = self.shape.glimpses;
        assert_eq!(masks.len(), rows * self.n_actions, "one mask per image");
        match glimpses {
            Glimpses::At(l) => assert_eq!(l.len(), rows * count * 2, "S locations per image"),
            Glimpses::Drawn { uniforms, .. } => {
                assert_eq!(uniforms.len(), rows * count * 2, "2·S uniforms per image");
            }
        }
        let _no_grad = tch::no_grad_guard();
        let n = rows as i64;
        let mut states: [Option<(Tensor, Tensor)>; 3] = [None, None, None];
        if let Some(context) = &self.context {
            let small = Tensor::from_slice(images)
                .view([n, 1, side as i64, side as i64])
                .adaptive_avg_pool2d([self.shape.context_size as i64; 2]);
            let start = context.forward(&small.flatten(1, -1)).relu();
            states[self.shape.context_init - 1] = Some((start.shallow_clone(), start));
        }
        // The uniform location of glimpse s from its first uniform pair.
        let uniform = |s: usize| -> Vec<f32> {
            match glimpses {
                Glimpses::At(l) => given(l, s, count),
                Glimpses::Drawn { uniforms, .. } => given(uniforms, s, count)
                    .iter()
                    .map(|u| u * 2.0 - 1.0)
                    .collect(),
            }
        };
        let mut locations = vec![0.0f32; rows * count * 2];
        let later = count.saturating_sub(1);
        let learned = !self.shape.random_locations;
        let (mut mus, mut sigmas) = if learned {
            (
                vec![0.0f32; rows * later * 2],
                vec![0.0f32; rows * later * 2],
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let mut current = uniform(0);
        let mut top = None;
        for s in 0..count {
            for (b, xy) in current.chunks(2).enumerate() {
                locations[(b * count + s) * 2..][..2].copy_from_slice(xy);
            }
            let patches = Tensor::from_slice(&self.glimpse_vectors(images, &current))
                .view([n, self.glimpse_len() as i64]);
            let place = Tensor::from_slice(&current).view([n, 2]);
            let both = Tensor::cat(
                &[
                    self.patch.forward(&patches).relu(),
                    self.place.forward(&place).relu(),
                ],
                1,
            );
            let features = self.merge[1]
                .forward(&self.merge[0].forward(&both).relu())
                .relu();
            let (h1, c1) = self.lstm[0].step(&features, states[0].as_ref());
            let (h2, c2) = self.lstm[1].step(&h1.relu(), states[1].as_ref());
            states[0] = Some((h1, c1));
            let relu2 = h2.relu();
            states[1] = Some((h2, c2));
            if s + 1 == count {
                top = Some(relu2);
                break;
            }
            if !learned {
                current = uniform(s + 1);
                continue;
            }
            let (h3, c3) = self.lstm[2].step(&relu2, states[2].as_ref());
            let x = self.location_hidden.forward(&h3.relu()).relu();
            states[2] = Some((h3, c3));
            let mu = self.mu.forward(&x).tanh();
            let sigma = self.sigma.forward(&x).softplus() + self.shape.sigma_min;
            let next = match glimpses {
                Glimpses::At(l) => given(l, s + 1, count),
                Glimpses::Drawn { sample: false, .. } => to_vec(&mu),
                Glimpses::Drawn {
                    uniforms,
                    sample: true,
                } => {
                    let u = Tensor::from_slice(&given(uniforms, s + 1, count)).view([n, 2]);
                    to_vec(&truncated_normal(&mu, &sigma, &u))
                }
            };
            for (b, (m, g)) in to_vec(&mu)
                .chunks(2)
                .zip(to_vec(&sigma).chunks(2))
                .enumerate()
            {
                mus[(b * later + s) * 2..][..2].copy_from_slice(m);
                sigmas[(b * later + s) * 2..][..2].copy_from_slice(g);
            }
            current = next;
        }
        let top = top.expect("at least one glimpse");
        let allowed: Vec<bool> = masks
            .chunks(self.n_actions)
            .flat_map(|mask| {
                let dead_end = !mask.contains(&true);
                mask.iter().map(move |&m| m || dead_end)
            })
            .collect();
        let forbidden = Tensor::from_slice(&allowed)
            .view([n, self.n_actions as i64])
            .logical_not();
        let logits = self
            .policy
            .forward(&top)
            .masked_fill(&forbidden, f64::NEG_INFINITY);
        let probabilities = logits.softmax(1, Kind::Float);
        let values = self.value.forward(&top).squeeze_dim(1);
        Raa3cOutput {
            logits: to_vec(&logits),
            probabilities: to_vec(&probabilities),
            values: to_vec(&values),
            locations,
            mu: mus,
            sigma: sigmas,
        }
    }
}

/// Glimpse `s`'s pair of each row of `rows` (rows of `count` pairs).
fn given(rows: &[f32], s: usize, count: usize) -> Vec<f32> {
    rows.chunks(count * 2)
        .flat_map(|row| [row[2 * s], row[2 * s + 1]])
        .collect()
}

/// The draw of N(μ, σ²) restricted to [-1, 1] at the uniforms `u` by the inverse
/// distribution function, op by op as `scaffolding.agents.raa3c.sample_location`.
fn truncated_normal(mu: &Tensor, sigma: &Tensor, u: &Tensor) -> Tensor {
    let low = ((-1.0f64 - mu) / sigma).special_ndtr();
    let high = ((1.0f64 - mu) / sigma).special_ndtr();
    let p = &low + u * (&high - &low);
    (mu + sigma * p.special_ndtri()).clamp(-1.0, 1.0)
}

fn to_vec(t: &Tensor) -> Vec<f32> {
    Vec::<f32>::try_from(t.contiguous().view([-1])).expect("the network's output is float32")
}

/// The hyper-parameters that shape no tensor, which the export writes into the weights'
/// metadata (`scaffolding.agents.raa3c.export_policy`), against the card: a card edited to
/// another glimpse count would otherwise load and run a network it does not describe. A file
/// without them (exported before they were written) is taken at the card's word.
fn check_unshaped(shape: &Raa3cShape, weights: &Path) -> Result<(), PolicyError> {
    let metadata = read_metadata(weights)?;
    let card = [
        ("glimpses", serde_json::json!(shape.glimpses)),
        ("eta", serde_json::json!(shape.eta)),
        ("context_init", serde_json::json!(shape.context_init)),
        (
            "random_locations",
            serde_json::json!(shape.random_locations),
        ),
        ("sigma_min", serde_json::json!(shape.sigma_min)),
    ];
    for (key, card) in card {
        let Some(text) = metadata.get(key) else {
            continue;
        };
        let found: serde_json::Value =
            serde_json::from_str(text).map_err(|e| PolicyError::Weights {
                path: weights.to_owned(),
                message: format!("its metadata `{key}` = {text:?} is not JSON ({e})"),
            })?;
        let same = match (card.as_f64(), found.as_f64()) {
            (Some(a), Some(b)) => a == b,
            _ => card == found,
        };
        if !same {
            return Err(PolicyError::CardWeights {
                key,
                card: card.to_string(),
                weights: found.to_string(),
            });
        }
    }
    Ok(())
}

/// The card's list of tensor shapes against the network its hyper-parameters build.
fn check_card_tensors(
    store: &nn::VarStore,
    listed: &BTreeMap<String, Vec<i64>>,
) -> Result<(), PolicyError> {
    let built: BTreeMap<String, Vec<i64>> = store
        .variables()
        .into_iter()
        .map(|(name, t)| (name, t.size()))
        .collect();
    for (name, shape) in &built {
        match listed.get(name) {
            None => {
                return Err(PolicyError::CardTensors {
                    message: format!("it lists no `{name}`"),
                });
            }
            Some(found) if found != shape => {
                return Err(PolicyError::CardTensors {
                    message: format!(
                        "it lists `{name}` as {found:?}, but its hyper-parameters make {shape:?}"
                    ),
                });
            }
            Some(_) => {}
        }
    }
    if let Some(name) = listed.keys().find(|n| !built.contains_key(*n)) {
        return Err(PolicyError::CardTensors {
            message: format!("it lists `{name}`, which its hyper-parameters do not make"),
        });
    }
    Ok(())
}

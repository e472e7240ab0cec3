//! The tactile dataset reader (`scaffolding.tactile.GlanceFile`): the glances of any bytes,
//! read in recovery mode, index by pose and answer nearest-glance queries, or fail with a
//! typed error.
#![no_main]

use std::collections::BTreeMap;

use libfuzzer_sys::fuzz_target;
use scaffolding::recording::Recording;
use scaffolding::tactile::PoseIndex;

fuzz_target!(|bytes: &[u8]| {
    let Ok(glances) = Recording::recover_bytes(bytes).recording.glances() else {
        return;
    };
    // Labels as `GlanceFile` assigns them: the index of the object's name among the sorted ones.
    let mut labels = BTreeMap::new();
    for g in &glances {
        labels.entry(g.object.as_str()).or_insert(0);
    }
    for (i, label) in labels.values_mut().enumerate() {
        *label = i;
    }
    let poses = glances
        .iter()
        .map(|g| (labels[g.object.as_str()], f64::from(g.x), f64::from(g.phi)));
    let Ok(index) = PoseIndex::new(labels.len(), poses) else {
        return;
    };
    for g in glances.iter().take(16) {
        let object = labels[g.object.as_str()];
        let k = index
            .nearest(object, f64::from(g.x), f64::from(g.phi))
            .expect("a recorded object");
        assert!(k < glances.len());
        let _ = index.nearest(object, -f64::from(g.phi), 2.0 * f64::from(g.x));
    }
});

//! Tactile glance datasets ([`tactile::GridDataset`]) written as recordings.

use std::path::Path;

use tactile::{GridDataset, STIMULI};

use super::{
    ChunkLimits, Glance, Provenance, RecordingError, RecordingWriter, TACTILE_TAXELS,
    TOPIC_PRESSURE,
};

/// Writes every glance of `dataset` into a new recording at `path` (through `PATH.partial`,
/// renamed when complete), calling `progress` after each; returns the number of messages.
pub fn write_dataset(
    dataset: &GridDataset,
    path: &Path,
    provenance: &Provenance,
    progress: &dyn Fn(),
) -> Result<u64, RecordingError> {
    if dataset.taxel_count != TACTILE_TAXELS {
        return Err(RecordingError::Schema {
            topic: TOPIC_PRESSURE.to_string(),
            reason: format!(
                "recordings hold {TACTILE_TAXELS} taxels a glance, the dataset has {}",
                dataset.taxel_count
            ),
        });
    }
    let mut writer = RecordingWriter::create(path, provenance, ChunkLimits::default())?;
    for i in 0..dataset.len() {
        let mut pressure = [0.0f32; TACTILE_TAXELS];
        pressure.copy_from_slice(dataset.pressure_of(i));
        writer.write_glance(&Glance {
            object: STIMULI[dataset.object[i]].name.to_string(),
            x: dataset.pose[i].x,
            phi: dataset.pose[i].phi,
            event: dataset.event[i].name().to_string(),
            depth: dataset.depth[i],
            pressure,
        })?;
        progress();
    }
    writer.finish()
}

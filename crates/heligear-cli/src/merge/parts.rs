//! The Parquet datasets of the shards: each shard's parts located in its
//! growing dataset file, and packed in case order into the merged one.

use super::*;

/// The Parquet magic that opens a growing dataset and each part in it.
pub(super) const MAGIC: &[u8; 4] = b"PAR1";
/// The longest run name a dataset's record holds (as the sink writes).
pub(super) const MAX_NAME: u32 = 4096;

/// Where each run's part lies in a shard's finished dataset: the records
/// its run appended (`[u32 LE name length][name][u64 LE part length][part,
/// a whole Parquet file]` after the magic, see `sink::pack`), up to the
/// dataset's footer; the last record of a name wins, as in the sink.
pub(super) fn dataset_parts(f: &mut File) -> std::io::Result<HashMap<String, (u64, u64)>> {
    let len = f.metadata()?.len();
    let mut parts = HashMap::new();
    let mut magic = [0u8; 4];
    f.seek(SeekFrom::Start(0))?;
    if f.read_exact(&mut magic).is_err() || &magic != MAGIC {
        return Ok(parts);
    }
    let mut at = 4u64;
    let mut record = || -> std::io::Result<Option<(String, u64, u64)>> {
        f.seek(SeekFrom::Start(at))?;
        let mut n = [0u8; 4];
        if f.read_exact(&mut n).is_err() {
            return Ok(None);
        }
        let name_len = u32::from_le_bytes(n);
        if name_len == 0 || name_len > MAX_NAME {
            return Ok(None);
        }
        let mut name = vec![0u8; name_len as usize];
        let mut l = [0u8; 8];
        if f.read_exact(&mut name).is_err() || f.read_exact(&mut l).is_err() {
            return Ok(None);
        }
        let Ok(name) = String::from_utf8(name) else {
            return Ok(None);
        };
        let part_len = u64::from_le_bytes(l);
        let start = at + 4 + u64::from(name_len) + 8;
        if part_len < 12 || start.checked_add(part_len).is_none_or(|end| end > len) {
            return Ok(None);
        }
        let (mut head, mut tail) = ([0u8; 4], [0u8; 4]);
        f.seek(SeekFrom::Start(start))?;
        f.read_exact(&mut head)?;
        f.seek(SeekFrom::Start(start + part_len - 4))?;
        f.read_exact(&mut tail)?;
        if &head != MAGIC || &tail != MAGIC {
            return Ok(None);
        }
        at = start + part_len;
        Ok(Some((name, start, part_len)))
    };
    while let Some((name, start, part_len)) = record()? {
        parts.insert(name, (start, part_len));
    }
    Ok(parts)
}

/// Where the parts of `names` (a shard's finished runs with data, in case
/// order) lie in the shard's dataset of `table`: `(name, start, length)`.
/// Each part is read whole, and its CRC-32 must be the run's checksum
/// `sums(table, name)`: a byte overwritten in a part is refused here.
pub(super) fn locate_parts(
    s: &ShardFolder,
    table: &str,
    names: &[String],
    sums: &dyn Fn(&str, &str) -> Option<u32>,
) -> Result<Located> {
    let src = s.dir.join(pq::dataset_file(table));
    let mut f = File::open(&src).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            bad(format!(
                "{}: missing: the shard folder is incomplete; rerun shard {} with --force",
                src.display(),
                s.shard
            ))
        } else {
            anyhow!(e).context(format!("reading {}", src.display()))
        }
    })?;
    let parts = dataset_parts(&mut f).with_context(|| format!("reading {}", src.display()))?;
    let parts = names
        .iter()
        .map(|name| {
            let &(start, len) = parts.get(name).ok_or_else(|| {
                bad(format!(
                    "{}: holds no data of case {name}; rerun shard {} with --force",
                    src.display(),
                    s.shard
                ))
            })?;
            let crc = crate::checksums::crc_of_range(&mut f, start, len)
                .with_context(|| format!("reading {}", src.display()))?;
            if Some(crc) != sums(table, name) {
                return Err(bad(format!(
                    "{}: the data of case {name} is not the data the shard wrote (its CRC-32 is not the one checksums.csv holds); rerun shard {} with --force",
                    src.display(),
                    s.shard
                )));
            }
            Ok((name.clone(), start, len))
        })
        .collect::<Result<_>>()?;
    Ok(Located { src, parts })
}

/// A shard's dataset and where its runs' parts lie in it, in case order.
pub(super) struct Located {
    pub(super) src: PathBuf,
    pub(super) parts: Vec<(String, u64, u64)>,
}

/// Writes OUT's growing dataset of `table` (as a run leaves it before its
/// footer) with the parts `shards` located, shard after shard.
pub(super) fn pack_dataset(out: &Path, table: &str, shards: &[Located]) -> Result<()> {
    let partial = out.join(format!("{}.partial", pq::dataset_file(table)));
    let tmp = tmp_name(&partial);
    let result = (|| -> Result<()> {
        let context = || format!("writing {}", tmp.display());
        let mut w = BufWriter::new(File::create(&tmp).with_context(context)?);
        w.write_all(MAGIC).with_context(context)?;
        for Located { src, parts } in shards {
            let reading = || format!("reading {}", src.display());
            let mut f = File::open(src).with_context(reading)?;
            for (name, start, len) in parts {
                w.write_all(&(name.len() as u32).to_le_bytes())
                    .and_then(|_| w.write_all(name.as_bytes()))
                    .and_then(|_| w.write_all(&len.to_le_bytes()))
                    .with_context(context)?;
                f.seek(SeekFrom::Start(*start)).with_context(reading)?;
                let copied = std::io::copy(&mut (&mut f).take(*len), &mut w)
                    .with_context(|| format!("copying {} into {}", src.display(), tmp.display()))?;
                if copied != *len {
                    return Err(anyhow!(
                        "{}: the data of case {name} ends early",
                        src.display()
                    ));
                }
            }
        }
        w.into_inner()
            .map_err(|e| anyhow!(e.into_error()))
            .with_context(context)?;
        fs::rename(&tmp, &partial).with_context(|| format!("writing {}", partial.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

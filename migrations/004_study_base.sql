-- What a sweep's or a replacement study's base run is, for display: the run parameters and price
-- values of its frozen snapshot, with the vehicle, prices and cycle or bank named as a run's
-- `inputs` are (id or preset name) instead of copied whole. NULL for studies queued before this
-- migration (their snapshot still holds everything).

ALTER TABLE sweeps ADD COLUMN base TEXT;
ALTER TABLE replace_studies ADD COLUMN base TEXT;

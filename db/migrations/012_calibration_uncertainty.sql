-- droptest results store, schema version 12: a calibration's uncertainty (docs/calibration.md,
-- "A calibration that predicts"). The priors it was given, its global phase, the posterior
-- standard deviations and correlations of its parameters at the optimum, the condition number,
-- which parameters the data cannot identify, and the bands of the figures it computed where it
-- was calibrated and where it predicts. NULL in an older calibration's rows, and where a value
-- is not defined (a free direction's infinite standard deviation is NULL, said by unidentified).
ALTER TABLE calibration ADD COLUMN global_method TEXT;        -- mlsl, crs2, isres; NULL: none
ALTER TABLE calibration ADD COLUMN global_evaluations INTEGER; -- its budget
ALTER TABLE calibration ADD COLUMN noise REAL;                 -- the figures' relative sd
ALTER TABLE calibration ADD COLUMN condition_number REAL;      -- of J^T W J, scaled; NULL: singular
ALTER TABLE calibration ADD COLUMN misfit REAL;                -- weighted RMS residual / noise
ALTER TABLE calibration ADD COLUMN unidentified INTEGER;       -- how many parameters

ALTER TABLE calibration_parameter ADD COLUMN prior_mean REAL;  -- NULL: no prior
ALTER TABLE calibration_parameter ADD COLUMN prior_sd REAL;
ALTER TABLE calibration_parameter ADD COLUMN sd REAL;          -- posterior; NULL: free
ALTER TABLE calibration_parameter ADD COLUMN unidentified INTEGER CHECK (unidentified IN (0, 1));

-- The parameters' correlations at the optimum, by their positions.
CREATE TABLE calibration_correlation (
    calibration_id INTEGER NOT NULL REFERENCES calibration (calibration_id) ON DELETE CASCADE,
    a              INTEGER NOT NULL,
    b              INTEGER NOT NULL,
    correlation    REAL NOT NULL CHECK (correlation BETWEEN -1.000001 AND 1.000001),
    PRIMARY KEY (calibration_id, a, b)
) STRICT, WITHOUT ROWID;

-- Every figure of the calibrated gear with its standard deviation from the parameters'
-- covariance (linearised, sqrt(g^T C g)), at the calibration's conditions and at the predicted
-- ones; the report prints +- 2 sd beside the calibrated row's figures.
CREATE TABLE calibration_band (
    calibration_id INTEGER NOT NULL REFERENCES calibration (calibration_id) ON DELETE CASCADE,
    condition_id   INTEGER NOT NULL REFERENCES condition (condition_id),
    role           TEXT NOT NULL CHECK (role IN ('calibration', 'prediction')),
    metric         TEXT NOT NULL,
    value          REAL,
    sd             REAL,                  -- NULL: unbounded (a free direction)
    PRIMARY KEY (calibration_id, condition_id, metric)
) STRICT, WITHOUT ROWID;

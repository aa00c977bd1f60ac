use super::*;

/// SGP4 verification set of Vallado, Crawford, Hujsak & Kelso (2006), "Revisiting
/// Spacetrack Report #3", AIAA 2006-6753: element sets from SGP4-VER.TLE and the TEME
/// states of tcppver.out (km, km/s) at the minutes after epoch given.
struct Vector {
    line1: &'static str,
    line2: &'static str,
    minutes: f64,
    r_km: [f64; 3],
    v_km_s: [f64; 3],
}

/// Position agreement with tcppver.out (km): the file prints 8 decimals.
const POSITION_TOL_KM: f64 = 1e-6;
/// Velocity agreement with tcppver.out (km/s): the file prints 9 decimals.
const VELOCITY_TOL_KM_S: f64 = 1e-9;

const VALLADO_2006: &[Vector] = &[
    // SGP4-VER.TLE 00005 (TEME example satellite), tcppver.out t = 0 and 360 min.
    Vector {
        line1: "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753",
        line2: "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667",
        minutes: 0.0,
        r_km: [7022.46529266, -1400.08296755, 0.03995155],
        v_km_s: [1.893841015, 6.405893759, 4.534807250],
    },
    Vector {
        line1: "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753",
        line2: "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667",
        minutes: 360.0,
        r_km: [-7154.03120202, -3783.17682504, -3536.19412294],
        v_km_s: [4.741887409, -4.151817765, -2.093935425],
    },
    // SGP4-VER.TLE 06251 (near Earth, normal drag), tcppver.out t = 0 and 120 min.
    Vector {
        line1: "1 06251U 62025E   06176.82412014  .00008885  00000-0  12808-3 0  3985",
        line2: "2 06251  58.0579  54.0425 0030035 139.1568 221.1854 15.56387291  6774",
        minutes: 0.0,
        r_km: [3988.31022699, 5498.96657235, 0.90055879],
        v_km_s: [-3.290032738, 2.357652820, 6.496623475],
    },
    Vector {
        line1: "1 06251U 62025E   06176.82412014  .00008885  00000-0  12808-3 0  3985",
        line2: "2 06251  58.0579  54.0425 0030035 139.1568 221.1854 15.56387291  6774",
        minutes: 120.0,
        r_km: [-3935.69800083, 409.10980837, 5471.33577327],
        v_km_s: [-3.374784183, -6.635211043, -1.942056221],
    },
    // SGP4-VER.TLE 28057 (near Earth, sun-synchronous, e ≈ 0), tcppver.out t = 0, 120.
    Vector {
        line1: "1 28057U 03049A   06177.78615833  .00000060  00000-0  35940-4 0  1836",
        line2: "2 28057  98.4283 247.6961 0000884  88.1964 271.9322 14.35478080140550",
        minutes: 0.0,
        r_km: [-2715.28237486, -6619.26436889, -0.01341443],
        v_km_s: [-1.008587273, 0.422782003, 7.385272942],
    },
    Vector {
        line1: "1 28057U 03049A   06177.78615833  .00000060  00000-0  35940-4 0  1836",
        line2: "2 28057  98.4283 247.6961 0000884  88.1964 271.9322 14.35478080140550",
        minutes: 120.0,
        r_km: [-1816.87920942, -1835.78762132, 6661.07926465],
        v_km_s: [2.325140071, 6.655669329, 2.463394512],
    },
];

#[test]
fn val_sgp4_matches_the_vallado_2006_verification_states() {
    for v in VALLADO_2006 {
        let text = format!("{}\n{}\n", v.line1, v.line2);
        let sets = parse(&text, ElementFormat::Tle, "test").unwrap();
        let (r, vel) = teme_state_km(&sets[0], v.minutes).unwrap();
        for k in 0..3 {
            assert!(
                (r[k] - v.r_km[k]).abs() < POSITION_TOL_KM,
                "{} t={} r={r:?}",
                &v.line1[2..7],
                v.minutes
            );
            assert!(
                (vel[k] - v.v_km_s[k]).abs() < VELOCITY_TOL_KM_S,
                "{} t={} v={vel:?}",
                &v.line1[2..7],
                v.minutes
            );
        }
    }
}

const ISS_NAME: &str = "ISS (ZARYA)";
const ISS_1: &str = "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927";
const ISS_2: &str = "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537";

#[test]
fn tle_files_with_and_without_name_lines() {
    let two = format!(
        "{ISS_1}\n{ISS_2}\n\n{}\n{}\n",
        VALLADO_2006[2].line1, VALLADO_2006[2].line2
    );
    let sets = parse(&two, ElementFormat::Tle, "t").unwrap();
    assert_eq!(sets.len(), 2);
    assert_eq!((sets[0].norad_id, sets[1].norad_id), (25544, 6251));
    let three = format!("0 {ISS_NAME}\r\n{ISS_1}\r\n{ISS_2}\r\n");
    let sets = parse(&three, ElementFormat::Tle, "t").unwrap();
    assert_eq!(sets[0].object_name.as_deref(), Some(ISS_NAME));
    assert_eq!(
        sets[0].epoch.format("%Y-%m-%dT%H:%M").to_string(),
        "2008-09-20T12:25"
    );
    assert_eq!(ElementFormat::sniff(&three), ElementFormat::Tle);
}

/// A file saved with a UTF-8 byte-order mark (Windows Notepad) reads as without it, in
/// every format, and the mark is not part of a TLE's object name.
#[test]
fn a_byte_order_mark_is_not_part_of_an_element_file() {
    let xml = omm_xml("2008-09-20T12:25:40.104192");
    let named = format!("0 {ISS_NAME}\r\n{ISS_1}\r\n{ISS_2}\r\n");
    let bare = format!("{ISS_1}\n{ISS_2}\n");
    for (text, format) in [
        (named.as_str(), ElementFormat::Tle),
        (bare.as_str(), ElementFormat::Tle),
        (OMM_KVN, ElementFormat::OmmKvn),
        (xml.as_str(), ElementFormat::OmmXml),
        (OMM_JSON, ElementFormat::OmmJson),
    ] {
        let marked = format!("\u{feff}{text}");
        assert_eq!(ElementFormat::sniff(&marked), format);
        let with = parse(&marked, format, "t").unwrap_or_else(|e| panic!("{format:?}: {e}"));
        assert_eq!(with, parse(text, format, "t").unwrap(), "{format:?}");
    }
    let sets = parse(&format!("\u{feff}{named}"), ElementFormat::Tle, "t").unwrap();
    assert_eq!(sets[0].object_name.as_deref(), Some(ISS_NAME));
}

#[test]
fn tle_checksum_and_epoch_errors_name_the_line() {
    let bad_sum = format!("{ISS_NAME}\n{ISS_1}\n{}8\n", &ISS_2[..68]);
    let e = parse(&bad_sum, ElementFormat::Tle, "t").unwrap_err();
    assert_eq!(
        (e.row(), e.field().as_deref()),
        (Some(3), Some("checksum")),
        "{e}"
    );
    // Day of year 400 in line 1 (checksum fixed up so only the epoch is wrong).
    let mut l1 = ISS_1.replace("08264.51782528", "08400.51782528");
    let sum = l1.as_bytes()[..68]
        .iter()
        .map(|&c| match c {
            b'0'..=b'9' => u32::from(c - b'0'),
            b'-' => 1,
            _ => 0,
        })
        .sum::<u32>()
        % 10;
    l1.replace_range(68..69, &sum.to_string());
    let e = parse(&format!("{l1}\n{ISS_2}\n"), ElementFormat::Tle, "t").unwrap_err();
    assert_eq!(
        (e.row(), e.field().as_deref()),
        (Some(1), Some("epoch")),
        "{e}"
    );
    assert!(e.to_string().contains("day of year 400"), "{e}");
    let e = parse(&format!("{ISS_1}\n"), ElementFormat::Tle, "t").unwrap_err();
    assert_eq!(e.row(), Some(1));
    assert_eq!(
        parse("\n\n", ElementFormat::Tle, "t").unwrap_err(),
        ElementsError::Empty
    );
}

const OMM_KVN: &str = "CCSDS_OMM_VERS = 2.0
CREATION_DATE = 2008-09-21T00:00:00
ORIGINATOR = TEST
OBJECT_NAME = ISS (ZARYA)
OBJECT_ID = 1998-067A
CENTER_NAME = EARTH
REF_FRAME = TEME
TIME_SYSTEM = UTC
MEAN_ELEMENT_THEORY = SGP4
COMMENT mean elements of the TLE above
EPOCH = 2008-09-20T12:25:40.104192
MEAN_MOTION = 15.72125391 [rev/day]
ECCENTRICITY = 0.0006703
INCLINATION = 51.6416 [deg]
RA_OF_ASC_NODE = 247.4627 [deg]
ARG_OF_PERICENTER = 130.5360 [deg]
MEAN_ANOMALY = 325.0288 [deg]
EPHEMERIS_TYPE = 0
CLASSIFICATION_TYPE = U
NORAD_CAT_ID = 25544
ELEMENT_SET_NO = 292
REV_AT_EPOCH = 56353
BSTAR = -0.11606E-4
MEAN_MOTION_DOT = -0.00002182
MEAN_MOTION_DDOT = 0.0
";

fn omm_xml(epoch: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ndm><omm id="CCSDS_OMM_VERS" version="2.0"><header><CREATION_DATE>2008-09-21T00:00:00</CREATION_DATE><ORIGINATOR>TEST</ORIGINATOR></header>
<body><segment><metadata><OBJECT_NAME>ISS (ZARYA)</OBJECT_NAME><OBJECT_ID>1998-067A</OBJECT_ID><CENTER_NAME>EARTH</CENTER_NAME><REF_FRAME>TEME</REF_FRAME><TIME_SYSTEM>UTC</TIME_SYSTEM><MEAN_ELEMENT_THEORY>SGP4</MEAN_ELEMENT_THEORY></metadata>
<data><meanElements><EPOCH>{epoch}</EPOCH><MEAN_MOTION units="rev/day">15.72125391</MEAN_MOTION><ECCENTRICITY>.0006703</ECCENTRICITY><INCLINATION>51.6416</INCLINATION><RA_OF_ASC_NODE>247.4627</RA_OF_ASC_NODE><ARG_OF_PERICENTER>130.5360</ARG_OF_PERICENTER><MEAN_ANOMALY>325.0288</MEAN_ANOMALY></meanElements>
<tleParameters><EPHEMERIS_TYPE>0</EPHEMERIS_TYPE><CLASSIFICATION_TYPE>U</CLASSIFICATION_TYPE><NORAD_CAT_ID>25544</NORAD_CAT_ID><ELEMENT_SET_NO>292</ELEMENT_SET_NO><REV_AT_EPOCH>56353</REV_AT_EPOCH><BSTAR>-.11606E-4</BSTAR><MEAN_MOTION_DOT>-.00002182</MEAN_MOTION_DOT><MEAN_MOTION_DDOT>0</MEAN_MOTION_DDOT></tleParameters></data></segment></body></omm></ndm>"#
    )
}

const OMM_JSON: &str = r#"[{"OBJECT_NAME":"ISS (ZARYA)","OBJECT_ID":"1998-067A","EPOCH":"2008-09-20T12:25:40.104192","MEAN_MOTION":15.72125391,"ECCENTRICITY":0.0006703,"INCLINATION":51.6416,"RA_OF_ASC_NODE":247.4627,"ARG_OF_PERICENTER":130.536,"MEAN_ANOMALY":325.0288,"EPHEMERIS_TYPE":0,"CLASSIFICATION_TYPE":"U","NORAD_CAT_ID":25544,"ELEMENT_SET_NO":292,"REV_AT_EPOCH":56353,"BSTAR":-1.1606e-5,"MEAN_MOTION_DOT":-2.182e-5,"MEAN_MOTION_DDOT":0}]"#;

/// The OMM encodings of the ISS element set agree with its TLE at the epoch and a day
/// later (km): the TLE's epoch is rounded to 1e-8 day (≈ 1 ms, ≈ 8 m along track).
const ENCODINGS_AGREE_KM: f64 = 0.02;

/// A TLE's columns 10–17 ("98067A  ") and an OMM's `OBJECT_ID` ("1998-067A") give the
/// same full designator; short forms of a year below 57 are of the 2000s.
#[test]
fn tle_and_omm_carry_the_same_international_designator() {
    let tle = parse(&format!("{ISS_1}\n{ISS_2}\n"), ElementFormat::Tle, "t").unwrap();
    assert_eq!(
        tle[0].international_designator().as_deref(),
        Some("1998-067A")
    );
    let xml = omm_xml("2008-09-20T12:25:40.104192");
    for (text, format) in [
        (OMM_KVN, ElementFormat::OmmKvn),
        (xml.as_str(), ElementFormat::OmmXml),
        (OMM_JSON, ElementFormat::OmmJson),
    ] {
        let sets = parse(text, format, "t").unwrap();
        assert_eq!(
            sets[0].international_designator().as_deref(),
            Some("1998-067A"),
            "{format:?}"
        );
    }
    for (text, full) in [
        ("93009B", Some("1993-009B")),
        ("93009B  ", Some("1993-009B")),
        ("1993-009b", Some("1993-009B")),
        ("05012A", Some("2005-012A")),
        ("57001B", Some("1957-001B")),
        ("", None),
        ("UNKNOWN", None),
        ("1993-09B", None),
    ] {
        assert_eq!(
            full_international_designator(text).as_deref(),
            full,
            "{text:?}"
        );
    }
}

#[test]
fn omm_in_kvn_xml_and_json_give_the_tle_s_orbit() {
    let tle = parse(&format!("{ISS_1}\n{ISS_2}\n"), ElementFormat::Tle, "t").unwrap();
    let xml = omm_xml("2008-09-20T12:25:40.104192");
    for (text, format) in [
        (OMM_KVN, ElementFormat::OmmKvn),
        (xml.as_str(), ElementFormat::OmmXml),
        (OMM_JSON, ElementFormat::OmmJson),
    ] {
        assert_eq!(ElementFormat::sniff(text), format);
        let sets = parse(text, format, "t").unwrap();
        assert_eq!(sets.len(), 1);
        assert_eq!(sets[0].norad_id, 25544);
        assert_eq!(sets[0].object_name.as_deref(), Some(ISS_NAME));
        for minutes in [0.0, 1440.0] {
            let (a, _) = teme_state_km(&sets[0], minutes).unwrap();
            let (b, _) = teme_state_km(&tle[0], minutes).unwrap();
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!(d < ENCODINGS_AGREE_KM, "{format:?} t={minutes}: {d} km");
        }
    }
}

#[test]
fn malformed_omm_names_the_field() {
    let e = parse(
        &OMM_KVN.replace("BSTAR = -0.11606E-4\n", ""),
        ElementFormat::OmmKvn,
        "t",
    )
    .unwrap_err();
    assert_eq!(e.field().as_deref(), Some("BSTAR"), "{e}");
    let e = parse(&omm_xml("2008-13-20T12:25:40"), ElementFormat::OmmXml, "t").unwrap_err();
    assert_eq!(e.field().as_deref(), Some("EPOCH"), "{e}");
    let e = parse(
        &OMM_JSON.replace("0.0006703", "1.5"),
        ElementFormat::OmmJson,
        "t",
    )
    .unwrap_err();
    assert_eq!(e.field().as_deref(), Some("ECCENTRICITY"), "{e}");
    let e = parse(
        &OMM_KVN.replace("INCLINATION = 51.6416", "INCLINATION = fifty"),
        ElementFormat::OmmKvn,
        "t",
    )
    .unwrap_err();
    assert_eq!(e.field().as_deref(), Some("INCLINATION"), "{e}");
    let e = parse(
        &omm_xml("x").replace("</MEAN_ANOMALY>", ""),
        ElementFormat::OmmXml,
        "t",
    )
    .unwrap_err();
    assert_eq!(e.field().as_deref(), Some("MEAN_ANOMALY"), "{e}");
}

/// An OMM is read strictly: a keyword given twice in one message (the orbit would be
/// the last one's, silently), one the OMM does not have (a misspelt optional keyword
/// would leave its default), and a message about another centre, in another frame or
/// time system than SGP4's are refused naming the keyword. A catalogue's own JSON fields
/// are read and left unused.
#[test]
fn an_omm_with_a_repeated_unknown_or_non_sgp4_keyword_is_refused_naming_it() {
    let refused = |text: &str, format: ElementFormat, keyword: &str, says: &str| {
        let e = parse(text, format, "t").unwrap_err();
        assert_eq!(e.field().as_deref(), Some(keyword), "{e}");
        assert!(e.to_string().contains(says), "{e}");
    };
    let twice = "is given twice";
    refused(
        &OMM_KVN.replace(
            "INCLINATION = 51.6416 [deg]",
            "INCLINATION = 51.6416
INCLINATION = 77.0",
        ),
        ElementFormat::OmmKvn,
        "INCLINATION",
        twice,
    );
    refused(
        &omm_xml("2008-09-20T12:25:40.104192").replace(
            "<INCLINATION>51.6416</INCLINATION>",
            "<INCLINATION>51.6416</INCLINATION><INCLINATION>77</INCLINATION>",
        ),
        ElementFormat::OmmXml,
        "INCLINATION",
        twice,
    );
    refused(
        &OMM_JSON.replace(
            "\"INCLINATION\":51.6416",
            "\"INCLINATION\":51.6416,\"INCLINATION\":99.0",
        ),
        ElementFormat::OmmJson,
        "INCLINATION",
        twice,
    );
    let unknown = "is not a keyword of an OMM";
    refused(
        &OMM_KVN.replace("MEAN_MOTION_DOT =", "MEAN_MOTION_DOTT ="),
        ElementFormat::OmmKvn,
        "MEAN_MOTION_DOTT",
        unknown,
    );
    refused(
        &OMM_JSON.replace("\"BSTAR\"", "\"FOO\":1,\"BSTAR\""),
        ElementFormat::OmmJson,
        "FOO",
        unknown,
    );
    for (from, to, keyword) in [
        ("CENTER_NAME = EARTH", "CENTER_NAME = MOON", "CENTER_NAME"),
        ("REF_FRAME = TEME", "REF_FRAME = GCRF", "REF_FRAME"),
        ("TIME_SYSTEM = UTC", "TIME_SYSTEM = TAI", "TIME_SYSTEM"),
    ] {
        refused(
            &OMM_KVN.replace(from, to),
            ElementFormat::OmmKvn,
            keyword,
            "SGP4 mean elements are",
        );
    }
    // a catalogue's OMM JSON with its own fields, and KVN user-defined keywords, are read
    let catalogue = OMM_JSON.replace(
        "\"BSTAR\"",
        "\"OBJECT_TYPE\":\"PAYLOAD\",\"PERIOD\":91.6,\"TLE_LINE1\":\"1 25544U\",\"BSTAR\"",
    );
    assert_eq!(
        parse(&catalogue, ElementFormat::OmmJson, "t")
            .unwrap()
            .len(),
        1
    );
    let user = OMM_KVN.replace("BSTAR =", "USER_DEFINED_STATION = CCS\nBSTAR =");
    assert_eq!(parse(&user, ElementFormat::OmmKvn, "t").unwrap().len(), 1);
    // Space-Track's OMM XML: the catalogue's data as user-defined parameters
    let space_track = omm_xml("2008-09-20T12:25:40.104192").replace(
        "</tleParameters>",
        "</tleParameters><userDefinedParameters>\
         <USER_DEFINED parameter=\"SEMIMAJOR_AXIS\">6730.960</USER_DEFINED>\
         <USER_DEFINED parameter=\"PERIOD\">91.589</USER_DEFINED>\
         <USER_DEFINED parameter=\"TLE_LINE1\">1 25544U 98067A</USER_DEFINED>\
         </userDefinedParameters>",
    );
    assert_eq!(
        parse(&space_track, ElementFormat::OmmXml, "t")
            .unwrap()
            .len(),
        1
    );
    let twice = space_track.replace("\"PERIOD\"", "\"SEMIMAJOR_AXIS\"");
    refused(
        &twice,
        ElementFormat::OmmXml,
        "USER_DEFINED_SEMIMAJOR_AXIS",
        "is given twice",
    );
}

/// Osculating elements of a low near-circular orbit against its TLE mean elements: a
/// and e differ by the short-period J2 terms (≈ 10 km, ≈ 1e-3), I, Ω by < 0.1°.
const OSCULATING_A_TOL_M: f64 = 20_000.0;
const OSCULATING_ANGLE_TOL_DEG: f64 = 0.1;

#[test]
fn records_without_elements_take_the_nearest_set() {
    use crate::domain::DailyRecord;
    let sets = parse(
        &format!("{ISS_1}\n{ISS_2}\n"),
        ElementFormat::Tle,
        "api:ops",
    )
    .unwrap();
    let day = |d: u32, elements| DailyRecord {
        date: chrono::NaiveDate::from_ymd_opt(2008, 9, d).unwrap(),
        alpha_deg: 10.0,
        delta_deg: 20.0,
        w_rpm: 30.0,
        sun_aspect_deg: None,
        elements,
        attitude_manoeuvre: false,
    };
    let own = crate::domain::OrbitalElementsDeg {
        a_m: 7e6,
        e: 0.001,
        i_deg: 25.0,
        raan_deg: 1.0,
        argp_deg: 2.0,
        mean_anomaly_deg: 3.0,
    };
    let (filled, uses) = fill_records(&[day(20, None), day(21, Some(own))], &sets);
    assert_eq!(filled[1].elements, Some(own));
    assert_eq!(uses.len(), 1);
    assert_eq!(uses[0].source, "api:ops");
    assert!((uses[0].offset_days + 0.5178).abs() < 1e-3, "{:?}", uses[0]);
    let el = filled[0].elements.unwrap();
    // n = 15.72125391 rev/day with WGS-72 μ → a ≈ 6730.9 km.
    let n_rad_s = 15.72125391 * std::f64::consts::TAU / 86_400.0;
    let a_mean_m = (3.986008e14 / (n_rad_s * n_rad_s)).cbrt();
    assert!((el.a_m - a_mean_m).abs() < OSCULATING_A_TOL_M, "{el:?}");
    assert!(
        (el.i_deg - 51.6416).abs() < OSCULATING_ANGLE_TOL_DEG,
        "{el:?}"
    );
    // Ω regresses ≈ 5°/day for the ISS: half a day before the epoch it is ≈ 2.6° larger.
    assert!((el.raan_deg - 247.4627 - 2.6).abs() < 0.5, "{el:?}");
    // Beyond the distance limit: no set reaches the day.
    let far = day(1, None);
    let mut late = far.clone();
    late.date = chrono::NaiveDate::from_ymd_opt(2008, 11, 30).unwrap();
    let (filled, uses) = fill_records(&[late], &sets);
    assert!(filled[0].elements.is_none() && uses.is_empty());
}

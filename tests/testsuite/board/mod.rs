//! Leaderboards: verified submission, integrity of the stored files, reproduction of
//! entries from their recipes, schema evolution (figures a board predates), and the
//! rendered page in a real browser.

mod html;
mod integrity;
mod reproduce;
mod schema;
mod submit;

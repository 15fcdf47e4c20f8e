pub mod enterprise_like;

//! The two Q-networks in burn, laid out exactly as the controller's ONNX contract
//! ([`vnplv_controller::network`]), so that their weights export tensor for tensor.

use burn::module::{Param, ParamId};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Linear, LinearConfig, Relu};
use burn::prelude::*;
use vnplv_controller::interfaces::local_view::{VIEW_SIZE, ViewLayout};
use vnplv_controller::network::{
    ACTIONS, CONV2, CONV3, ConvSpec, FLAT, Family, HIDDEN, VVN_INPUTS, conv1_of,
};

/// A Q-network of either family: flat inputs `[batch, family.input_len()]` to `[batch, 8]`.
pub trait QNetwork: Module + Clone + core::fmt::Debug + Send + 'static {
    /// The network's family.
    fn family(&self) -> Family;
    /// Q-values of a batch of flat inputs.
    fn forward(&self, x: Tensor<2>) -> Tensor<2>;
    /// The weights in the order and layout of [`Family::tensors`] (ONNX layout: Gemm weights
    /// `[out, in]`).
    fn tensors(&self) -> Vec<Vec<f32>>;
    /// Replaces the weights with `tensors` (the layout [`QNetwork::tensors`] gives), each
    /// parameter under a fixed id (its slot), so that an optimiser's saved state finds it.
    fn with_tensors(self, tensors: &[Vec<f32>], device: &Device) -> Self;
}

/// The VNPLV CNN over a view of one layout: three valid convolutions, then two dense layers.
#[derive(Module, Debug)]
pub struct VnplvNet {
    #[module(skip)]
    layout: ViewLayout,
    conv1: Conv2d,
    conv2: Conv2d,
    conv3: Conv2d,
    fc1: Linear,
    fc2: Linear,
    relu: Relu,
}

fn conv(spec: ConvSpec, device: &Device) -> Conv2d {
    Conv2dConfig::new([spec.in_c, spec.out_c], [spec.k, spec.k])
        .with_stride([spec.stride, spec.stride])
        .init(device)
}

impl VnplvNet {
    /// A freshly initialised network over views of `layout` (burn's default initialisers,
    /// from the device's seed).
    pub fn new(device: &Device, layout: ViewLayout) -> Self {
        Self {
            layout,
            conv1: conv(conv1_of(layout), device),
            conv2: conv(CONV2, device),
            conv3: conv(CONV3, device),
            fc1: LinearConfig::new(FLAT, HIDDEN).init(device),
            fc2: LinearConfig::new(HIDDEN, ACTIONS).init(device),
            relu: Relu::new(),
        }
    }
}

/// The VVN MLP on four coordinates.
#[derive(Module, Debug)]
pub struct VvnNet {
    fc1: Linear,
    fc2: Linear,
    fc3: Linear,
    relu: Relu,
}

impl VvnNet {
    /// A freshly initialised network.
    pub fn new(device: &Device) -> Self {
        Self {
            fc1: LinearConfig::new(VVN_INPUTS, HIDDEN).init(device),
            fc2: LinearConfig::new(HIDDEN, HIDDEN).init(device),
            fc3: LinearConfig::new(HIDDEN, ACTIONS).init(device),
            relu: Relu::new(),
        }
    }
}

fn values<const D: usize>(p: &Param<Tensor<D>>) -> Vec<f32> {
    p.val()
        .into_data()
        .convert::<f32>()
        .try_into_vec()
        .unwrap_or_default()
}

fn bias_values(p: &Option<Param<Tensor<1>>>) -> Vec<f32> {
    p.as_ref().map(values).unwrap_or_default()
}

/// A dense layer's weights in ONNX Gemm layout `[out, in]` (burn keeps `[in, out]`).
fn gemm_weights(l: &Linear) -> Vec<f32> {
    let [d_in, d_out] = l.weight.val().dims();
    let w = values(&l.weight);
    let mut t = vec![0.0; w.len()];
    for i in 0..d_in {
        for o in 0..d_out {
            t[o * d_in + i] = w[i * d_out + o];
        }
    }
    t
}

/// A parameter of `value` with the fixed id `id`. burn gives each new parameter a random id and
/// keys the optimiser's state by it: with random ids, the state a checkpoint saved matched no
/// parameter of the resumed run, and `--resume` restarted every Adam moment from zero.
fn param<const D: usize>(id: u64, value: Tensor<D>) -> Param<Tensor<D>> {
    let mut p = Param::from_tensor(value);
    p.id = ParamId::from(id);
    p
}

/// Layer `layer`'s weight and bias (ids `2·layer` and `2·layer + 1`) from `w` (Gemm layout)
/// and `b`.
fn set_linear(l: &mut Linear, layer: u64, w: &[f32], b: &[f32], device: &Device) {
    let [d_in, d_out] = l.weight.val().dims();
    let mut burn_w = vec![0.0; d_in * d_out];
    for i in 0..d_in {
        for o in 0..d_out {
            burn_w[i * d_out + o] = w[o * d_in + i];
        }
    }
    l.weight = param(
        2 * layer,
        Tensor::from_data(TensorData::new(burn_w, [d_in, d_out]), device),
    );
    l.bias = Some(param(
        2 * layer + 1,
        Tensor::from_data(TensorData::new(b.to_vec(), [d_out]), device),
    ));
}

/// As [`set_linear`], for a convolution (OIHW weights).
fn set_conv(c: &mut Conv2d, layer: u64, w: &[f32], b: &[f32], device: &Device) {
    let dims = c.weight.val().dims();
    c.weight = param(
        2 * layer,
        Tensor::from_data(TensorData::new(w.to_vec(), dims), device),
    );
    c.bias = Some(param(
        2 * layer + 1,
        Tensor::from_data(TensorData::new(b.to_vec(), [dims[0]]), device),
    ));
}

impl QNetwork for VnplvNet {
    fn family(&self) -> Family {
        Family::Vnplv(self.layout)
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let [b, _] = x.dims();
        let x = x.reshape([b, self.layout.channels(), VIEW_SIZE, VIEW_SIZE]);
        let x = self.relu.forward(self.conv1.forward(x));
        let x = self.relu.forward(self.conv2.forward(x));
        let x = self.relu.forward(self.conv3.forward(x));
        let x = x.reshape([b, FLAT]);
        let x = self.relu.forward(self.fc1.forward(x));
        self.fc2.forward(x)
    }

    fn tensors(&self) -> Vec<Vec<f32>> {
        vec![
            values(&self.conv1.weight),
            bias_values(&self.conv1.bias),
            values(&self.conv2.weight),
            bias_values(&self.conv2.bias),
            values(&self.conv3.weight),
            bias_values(&self.conv3.bias),
            gemm_weights(&self.fc1),
            bias_values(&self.fc1.bias),
            gemm_weights(&self.fc2),
            bias_values(&self.fc2.bias),
        ]
    }

    fn with_tensors(mut self, t: &[Vec<f32>], device: &Device) -> Self {
        set_conv(&mut self.conv1, 0, &t[0], &t[1], device);
        set_conv(&mut self.conv2, 1, &t[2], &t[3], device);
        set_conv(&mut self.conv3, 2, &t[4], &t[5], device);
        set_linear(&mut self.fc1, 3, &t[6], &t[7], device);
        set_linear(&mut self.fc2, 4, &t[8], &t[9], device);
        self
    }
}

impl QNetwork for VvnNet {
    fn family(&self) -> Family {
        Family::Vvn
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let x = self.relu.forward(self.fc1.forward(x));
        let x = self.relu.forward(self.fc2.forward(x));
        self.fc3.forward(x)
    }

    fn tensors(&self) -> Vec<Vec<f32>> {
        vec![
            gemm_weights(&self.fc1),
            bias_values(&self.fc1.bias),
            gemm_weights(&self.fc2),
            bias_values(&self.fc2.bias),
            gemm_weights(&self.fc3),
            bias_values(&self.fc3.bias),
        ]
    }

    fn with_tensors(mut self, t: &[Vec<f32>], device: &Device) -> Self {
        set_linear(&mut self.fc1, 0, &t[0], &t[1], device);
        set_linear(&mut self.fc2, 1, &t[2], &t[3], device);
        set_linear(&mut self.fc3, 2, &t[4], &t[5], device);
        self
    }
}
